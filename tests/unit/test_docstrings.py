"""Every public function on brdffit's face names each of its parameters in its docstring, and annotates them.

``brdffit.fit`` is the model: a ``- ``name``: …`` list, or the name in double backticks in the
prose.  The API pages are rendered from these docstrings (mkdocstrings), so a parameter missing
here is missing there.  Classes are left out: their fields are documented as attributes.
``**kwargs`` need an annotation but no entry of their own.  Since 2026-12-22 (issue #36) there
are no gaps: a new function or parameter must come documented and annotated.
"""

import inspect

import pytest

import brdffit

FUNCTIONS = sorted(name for name in brdffit._LOCATIONS if inspect.isfunction(inspect.unwrap(getattr(brdffit, name))))


def test_the_face_has_functions():
    assert {"fit", "fit_batch", "posterior", "read_csv"} <= set(FUNCTIONS)


@pytest.mark.parametrize("name", FUNCTIONS)
def test_every_parameter_is_documented(name):
    function = inspect.unwrap(getattr(brdffit, name))
    doc = inspect.getdoc(function) or ""
    parameters = [p for p in inspect.signature(function).parameters.values() if p.kind is not p.VAR_KEYWORD]
    missing = {p.name for p in parameters if f"``{p.name}``" not in doc}
    assert not missing, f"brdffit.{name}: {sorted(missing)} not named in the docstring (as ``name``)"


@pytest.mark.parametrize("name", FUNCTIONS)
def test_every_parameter_is_annotated(name):
    signature = inspect.signature(inspect.unwrap(getattr(brdffit, name)))
    missing = {p.name for p in signature.parameters.values() if p.annotation is p.empty}
    if signature.return_annotation is signature.empty:
        missing.add("return")
    assert not missing, f"brdffit.{name}: {sorted(missing)} without annotations"
