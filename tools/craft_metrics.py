"""Counts that the craft review tracks: calls with seven or more positional arguments, and imports
that reach into another package's private module or name.

    python tools/craft_metrics.py [--list]

The private imports are counted by the rule of the import-linter contract in tools/import_privacy.py
(which pyproject.toml's exceptions, if any, do not apply to here).
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def private_cross_imports() -> list[tuple[str, int, str]]:
    """(importer, line, what) for each import of another package's private module or name: the rule of the
    import-linter contract (``tools/import_privacy.py``), over the same graph, with no exception."""
    import grimp

    sys.path.insert(0, str(ROOT))
    from tools.import_privacy import find_breaches

    graph = grimp.build_graph("brdffit", "data_synth", cache_dir=None)
    return [(b["importer"], b["line_number"], b["imported"]) for b in find_breaches(graph, "brdffit")]


def long_positional_calls(path: Path, threshold: int = 7):
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            positional = [a for a in node.args if not isinstance(a, ast.Starred)]
            if len(positional) >= threshold:
                yield node.lineno, ast.unparse(node.func)


def main(argv: list[str]) -> int:
    show = "--list" in argv
    files = sorted([*ROOT.glob("brdffit/**/*.py"), *ROOT.glob("data_synth/**/*.py")])
    crossing = private_cross_imports()
    calls = [(p, line, what) for p in files for line, what in long_positional_calls(p)]
    if show:
        for importer, line, what in crossing:
            print(f"private import  {importer}:{line}  {what}")
        for p, line, what in calls:
            print(f"positional call {p.relative_to(ROOT)}:{line}  {what}(")
    print(f"imports of another package's private module or name: {len(crossing)}")
    print(f"calls with seven or more positional arguments: {len(calls)}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
