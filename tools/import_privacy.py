"""An import-linter contract type: no package imports another package's private modules or names.

Registered in ``pyproject.toml`` (``[tool.importlinter] contract_types``) and checked by
``lint-imports``, which puts the folder it runs in (the repository root) on ``sys.path``.

A *package* is a subpackage of the ``shared_root`` package (``brdffit.fitting``, ``brdffit.io``,
...) or any other root package as a whole (``data_synth``); the shared root's own top-level
modules (``brdffit/data.py``, ``brdffit/_xla.py``, ...) form one more package, ``brdffit``.  A
module is *private* when a part of its name below its package starts with ``_``; a name is
private when it starts with ``_``.  Dunder names (``__version__``, ``__init__``) are not private,
as in import-linter's own ``private_modules`` contract.  Outside its package a module may not
import

* a private module of another package (``brdffit.io._atomic`` from ``brdffit.report``), except
  the shared root's top-level private modules (``brdffit._xla``), which are the shared bottom
  layer and may be imported from anywhere;
* a private name of another package's module, the shared root's top-level modules included
  (``from ..report.json import _clean``, ``from .._caches import _FOLDER``).

``tools/craft_metrics.py`` counts private imports with this rule (``find_breaches``).  ``ignored_imports``
lists the exceptions, whole (importer -> imported) imports, as in import-linter's own contracts.
grimp's graph gives each import's module and line, not the names a ``from`` import takes (its
``line_contents`` is the first line only), so those are read from the importer's source.
"""

from __future__ import annotations

import ast
import importlib.util
from functools import cache
from pathlib import Path
from typing import Any

import grimp
from importlinter import Contract, ContractCheck, fields, output
from importlinter.application import contract_utils


def _is_private(part: str) -> bool:
    return part.startswith("_") and not (part.startswith("__") and part.endswith("__"))


@cache
def _module_file(module: str) -> Path | None:
    """The source file of ``module`` (``__init__.py`` for a package), below its root package's folder."""
    root, *rest = module.split(".")
    spec = importlib.util.find_spec(root)  # a top-level name: found, not imported
    if spec is None or not spec.submodule_search_locations:
        return None
    path = Path(next(iter(spec.submodule_search_locations))).joinpath(*rest)
    path = path / "__init__.py" if path.is_dir() else path.with_suffix(".py")
    return path if path.is_file() else None


def _is_package(module: str) -> bool:
    path = _module_file(module)
    return path is not None and path.name == "__init__.py"


@cache
def _source_tree(module: str) -> ast.Module | None:
    path = _module_file(module)
    try:
        return None if path is None else ast.parse(path.read_text(encoding="utf-8"))
    except (OSError, SyntaxError):
        return None


def _from_statements(importer: str, line: int) -> list[tuple[str, list[str]]] | None:
    """Each ``from X import a, b`` of ``importer`` on ``line``: (X resolved to an absolute name, [a, b])."""
    tree = _source_tree(importer)
    if tree is None:
        return None
    base = importer.split(".") if _is_package(importer) else importer.split(".")[:-1]
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.lineno == line:
            if node.level:
                parts = base[: len(base) - node.level + 1] + ([node.module] if node.module else [])
                source = ".".join(parts)
            else:
                source = node.module or ""
            found.append((source, [alias.name for alias in node.names]))
    return found


def find_breaches(graph: grimp.ImportGraph, shared_root: str) -> list[dict[str, Any]]:
    """Every import in ``graph`` that breaks the rule (the module docstring), one dict per breach:
    importer, imported (the module, or ``module.name`` for a private name), line number and why."""
    modules = set(graph.modules)
    breaches = []
    for importer in sorted(modules):
        for imported in sorted(graph.find_modules_directly_imported_by(importer)):
            for detail in graph.get_import_details(importer=importer, imported=imported):
                line = detail["line_number"]
                breaches += [
                    {"importer": importer, "imported": what, "line_number": line, "why": why}
                    for what, why in _breaches(importer, imported, line, modules, shared_root)
                ]
    return breaches


def _package_of(module: str, shared_root: str) -> str:
    parts = module.split(".")
    if parts[0] != shared_root:
        return parts[0]
    if len(parts) > 2 or (len(parts) == 2 and _is_package(module)):
        return ".".join(parts[:2])
    return parts[0]


def _breaches(importer: str, imported: str, line: int, modules: set[str], shared_root: str):
    own, other = _package_of(importer, shared_root), _package_of(imported, shared_root)
    if own == other:
        return
    below = imported.split(".")[len(other.split(".")) :]
    if other != shared_root and any(_is_private(part) for part in below):
        yield imported, "a private module of another package"
        return
    statements = _from_statements(importer, line)
    if statements is None:
        yield imported, "an import whose source could not be read"
        return
    for source, names in statements:
        if source != imported:  # ``from package import module``: the module itself was checked above
            continue
        for name in names:
            if _is_private(name) and f"{source}.{name}" not in modules:
                yield f"{imported}.{name}", "a private name of another package's module"


class PrivateImportsContract(Contract):
    """No module imports another package's private modules or names (the module docstring gives the rule).

    Configuration options:

        - shared_root: the root package whose subpackages are each a package, and whose own
          top-level modules are shared by all (``brdffit``).
        - ignored_imports: imports (``importer -> imported``, wildcards allowed) that may break
          the rule, each with its justification beside it in ``pyproject.toml``. (Optional.)
        - unmatched_ignored_imports_alerting: ``none``, ``warn`` or ``error`` (the default) when an
          ignored import is no longer in the graph.
    """

    type_name = "private_imports"

    shared_root = fields.StringField()
    ignored_imports = fields.SetField(subfield=fields.ImportExpressionField(), required=False)
    unmatched_ignored_imports_alerting = fields.EnumField(
        contract_utils.AlertLevel, default=contract_utils.AlertLevel.ERROR
    )

    def check(self, graph: grimp.ImportGraph, verbose: bool, **kwargs: Any) -> ContractCheck:
        removal = contract_utils.remove_ignored_imports_and_report(
            graph=graph,
            ignored_imports=self.ignored_imports,  # type: ignore[arg-type]
            unmatched_alerting=self.unmatched_ignored_imports_alerting,  # type: ignore[arg-type]
        )
        breaches = find_breaches(graph, self.shared_root)
        return ContractCheck(
            kept=not breaches,
            warnings=list(removal.warnings),
            ignored_import_count=removal.ignored_import_count,
            metadata={"breaches": breaches},
        )

    def render_broken_contract(self, check: ContractCheck) -> None:
        output.print_error("Private modules and names may be imported only from within their own package:", bold=False)
        output.new_line()
        for breach in check.metadata["breaches"]:
            output.print_error(
                f"- {breach['importer']} -> {breach['imported']} (l.{breach['line_number']}): {breach['why']}",
                bold=False,
            )
        output.new_line()
