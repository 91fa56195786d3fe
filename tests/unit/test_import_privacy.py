"""The import-linter contract against private imports (tools/import_privacy.py), on a small package tree of its own."""

from __future__ import annotations

import sys
import textwrap

import pytest

grimp = pytest.importorskip("grimp")
pytest.importorskip("importlinter")

from tools.import_privacy import PrivateImportsContract  # noqa: E402

FILES = {
    "privroot/__init__.py": "__version__ = '1'\n",
    "privroot/_shared.py": "def helper(): ...\ndef _hidden(): ...\n",
    "privroot/top.py": "from .sub._impl import thing\n",  # a top-level module is a package of its own
    "privroot/sub/__init__.py": "from ._impl import thing\n",
    "privroot/sub/_impl.py": "from .face import _private_fn\ndef thing(): ...\n",  # within its package
    "privroot/sub/face.py": "def _private_fn(): ...\ndef public(): ...\n",
    "privroot/user/__init__.py": "",
    "privroot/user/good.py": """
        from .. import __version__
        from .._shared import helper
        from ..sub import face, thing
        from ..sub.face import public
        import privroot._shared
    """,
    "privroot/user/bad.py": """
        from ..sub._impl import thing
        from ..sub.face import (
            public,
            _private_fn,
        )
        def later():
            from .._shared import _hidden
    """,
    "privother/__init__.py": "from privroot.sub import _impl\nfrom privroot._shared import helper\n",
}


@pytest.fixture
def graph(tmp_path, monkeypatch):
    for name, text in FILES.items():
        path = tmp_path / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text).lstrip("\n"))
    monkeypatch.syspath_prepend(str(tmp_path))
    yield grimp.build_graph("privroot", "privother", cache_dir=None)
    for name in [m for m in sys.modules if m.startswith(("privroot", "privother"))]:
        del sys.modules[name]


def _check(graph, **options):
    contract = PrivateImportsContract(
        name="privacy",
        session_options={"root_packages": ["privroot", "privother"]},
        contract_options={"shared_root": "privroot", **options},
    )
    return contract.check(graph, verbose=False)


def test_every_private_import_across_packages_breaks_the_contract_and_nothing_else(graph):
    check = _check(graph)
    assert not check.kept
    found = {(b["importer"], b["imported"], b["line_number"]) for b in check.metadata["breaches"]}
    assert found == {
        ("privroot.top", "privroot.sub._impl", 1),
        ("privroot.user.bad", "privroot.sub._impl", 1),
        ("privroot.user.bad", "privroot.sub.face._private_fn", 2),  # a name on a later line of the statement
        ("privroot.user.bad", "privroot._shared._hidden", 7),  # inside a function; the shared module's name
        ("privother", "privroot.sub._impl", 1),  # from a package import a private module
    }


def test_ignored_imports_are_exceptions_and_a_stale_one_is_an_error(graph):
    ignored = ["privroot.top -> privroot.sub._impl", "privroot.user.bad -> privroot.**"]
    check = _check(graph, ignored_imports=ignored)
    found = {(b["importer"], b["imported"]) for b in check.metadata["breaches"]}
    assert found == {("privother", "privroot.sub._impl")}
    with pytest.raises(Exception, match="privroot.user.good -> privroot.sub._impl"):
        _check(graph, ignored_imports=["privroot.user.good -> privroot.sub._impl"])
