"""Counts that the craft review tracks: calls with seven or more positional arguments, and imports
that reach into another package's private module or name.

    python tools/craft_metrics.py [--list]

A "package" is a subpackage of brdffit (brdffit.fitting, brdffit.io, ...), or data_synth; brdffit's
own top-level private modules (brdffit/_xla.py, brdffit/_atomic.py, ...) are the shared bottom layer
and may be imported from anywhere.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _package_of(module: str) -> str:
    parts = module.split(".")
    if parts[0] == "brdffit" and len(parts) > 2:
        return ".".join(parts[:2])
    if parts[0] == "brdffit" and len(parts) == 2 and (ROOT / "brdffit" / parts[1]).is_dir():
        return module
    return parts[0] if parts[0] != "brdffit" else "brdffit"


def _resolve(module: str, node: ast.ImportFrom, is_package: bool) -> str:
    if not node.level:
        return node.module or ""
    base = module.split(".")
    base = base if is_package else base[:-1]
    base = base[: len(base) - node.level + 1]
    return ".".join(base + ([node.module] if node.module else []))


def _is_private(name: str) -> bool:
    """``_name`` is private; a dunder (``__version__``, ``__init__``) is not (import-linter's rule too)."""
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def private_cross_imports(path: Path):
    module = _module_name(path)
    own = _package_of(module)
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        targets = []
        if isinstance(node, ast.ImportFrom):
            source = _resolve(module, node, path.name == "__init__.py")
            targets = [(source, alias.name) for alias in node.names]
        elif isinstance(node, ast.Import):
            targets = [(alias.name, None) for alias in node.names]
        for source, name in targets:
            if not source.startswith(("brdffit", "data_synth")):
                continue
            other = _package_of(source)
            if other == own or other == "brdffit":
                # the root's own private modules are the shared bottom layer; a private *name* from one counts
                private_name = bool(name) and _is_private(name) and not (ROOT / "brdffit" / f"{name}.py").exists()
                if other == "brdffit" and own != "brdffit" and private_name:
                    yield node.lineno, f"{source}.{name}"
                continue
            private_module = any(_is_private(part) for part in source.split(".")[2:])
            private_name = bool(name) and _is_private(name)
            if private_module or private_name:
                yield node.lineno, f"{source}" + (f".{name}" if name else "")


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
    crossing = [(p, line, what) for p in files for line, what in private_cross_imports(p)]
    calls = [(p, line, what) for p in files for line, what in long_positional_calls(p)]
    if show:
        for p, line, what in crossing:
            print(f"private import  {p.relative_to(ROOT)}:{line}  {what}")
        for p, line, what in calls:
            print(f"positional call {p.relative_to(ROOT)}:{line}  {what}(")
    print(f"imports of another package's private module or name: {len(crossing)}")
    print(f"calls with seven or more positional arguments: {len(calls)}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
