"""Every public function on brdffit's face names each of its parameters in its docstring, and annotates them.

``brdffit.fit`` is the model: a ``- ``name``: …`` list, or the name in double backticks in the
prose.  The API pages are rendered from these docstrings (mkdocstrings), so a parameter missing
here is missing there.  Classes are left out: their fields are documented as attributes.

``UNDOCUMENTED`` and ``UNANNOTATED`` are the gaps known on 2026-12-22 (issue #36): each test
fails when a function gains a gap and when one of these is closed, so the lists only shrink.
"""

import inspect

import pytest

import brdffit

FUNCTIONS = sorted(name for name in brdffit._LOCATIONS if inspect.isfunction(inspect.unwrap(getattr(brdffit, name))))

UNDOCUMENTED = {
    "brdf_cos_to_brdf": {"brdf_cos", "theta"},
    "brdf_to_brdf_cos": {"brdf", "theta"},
    "brdf_to_reflectance_factor": {"brdf"},
    "compare": {"measurements", "models"},
    "compare_posteriors": {"measurements", "draws"},
    "directional_albedo": {"model", "params", "theta_i", "n_theta", "n_phi"},
    "evaluate": {"model", "theta_i", "phi_i", "theta_o", "phi_o"},
    "least_squares": {"x0", "args", "rtol", "atol", "max_steps", "throw"},
    "posterior": {"fit", "walkers", "thin", "seed", "progress", "theta_max", "retro_hole", "options", "resume"},
    "problems_from_arrays": {"loss"},
    "problems_from_measurements": {"measurements", "loss", "theta_max", "retro_hole"},
    "read_csv": {"path"},
    "read_measurements": {"path", "format"},
    "reflectance_factor_to_brdf": {"factor"},
    "write_csv": {"path", "comments"},
    "write_measurements": {"path"},
}

UNANNOTATED = {
    "brdf_cos_to_brdf": {"brdf_cos", "theta", "return"},
    "brdf_to_brdf_cos": {"brdf", "theta", "return"},
    "brdf_to_reflectance_factor": {"brdf", "return"},
    "compare": {"progress", "kwargs"},
    "compare_posteriors": {"kwargs"},
    "directional_albedo": {"theta_i", "n_theta", "n_phi"},
    "evaluate": {"theta_i", "phi_i", "theta_o", "phi_o"},
    "fit": {"return"},
    "least_squares": {"x0", "args"},
    "posterior": {"model", "checkpoint"},
    "problems_from_arrays": {"wi", "wo", "values", "stderr", "weight"},
    "read_csv": {"path"},
    "read_instrument": {"path"},
    "read_measurements": {"path"},
    "reflectance_factor_to_brdf": {"factor", "return"},
    "write_csv": {"path", "comments"},
    "write_measurements": {"path"},
}


def test_the_face_has_functions():
    assert {"fit", "fit_batch", "posterior", "read_csv"} <= set(FUNCTIONS)
    assert set(UNDOCUMENTED) | set(UNANNOTATED) <= set(FUNCTIONS)


@pytest.mark.parametrize("name", FUNCTIONS)
def test_every_parameter_is_documented(name):
    function = inspect.unwrap(getattr(brdffit, name))
    doc = inspect.getdoc(function) or ""
    parameters = [p for p in inspect.signature(function).parameters.values() if p.kind is not p.VAR_KEYWORD]
    missing = {p.name for p in parameters if f"``{p.name}``" not in doc}
    assert missing == UNDOCUMENTED.get(name, set()), f"brdffit.{name}: not named in the docstring (as ``name``)"


@pytest.mark.parametrize("name", FUNCTIONS)
def test_every_parameter_is_annotated(name):
    signature = inspect.signature(inspect.unwrap(getattr(brdffit, name)))
    missing = {p.name for p in signature.parameters.values() if p.annotation is p.empty}
    if signature.return_annotation is signature.empty:
        missing.add("return")
    assert missing == UNANNOTATED.get(name, set()), f"brdffit.{name}: without annotations"
