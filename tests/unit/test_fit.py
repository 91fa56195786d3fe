"""Fitting: parameter recovery, starts, transforms, flags, errors.

Design for recovery (stated, as the issue asks): a full-hemisphere grid,
θi = 0, 15, …, 75°, θo every 5° up to 80°, φo every 15°, a 3° retro hole
(2,304 samples), 1 % relative (log-normal) noise with its stderr.
"""

import numpy as np
import pytest

import brdffit
import data_synth
from brdffit import FitError
from brdffit._format import round_to_error
from tests.html_cells import cells

DESIGN = data_synth.make_design(
    "hemisphere", theta_i=[0, 15, 30, 45, 60, 75], theta_step=5.0, phi_step=15.0, theta_max=80.0, retro_hole=3.0
)
TRUTHS = {
    "phong": {"kd": 0.1, "ks": 0.5, "n": 40.0},
    "blinn_phong": {"kd": 0.1, "ks": 0.5, "n": 60.0},
    "gaussian": {"kd": 0.1, "ks": 0.5, "m": 0.15},
    "beckmann": {"kd": 0.1, "ks": 0.5, "sigma": 0.2},
    "ggx": {"kd": 0.1, "ks": 0.5, "alpha": 0.15},
    "ggx_aniso": {"kd": 0.1, "ks": 0.5, "alpha_x": 0.1, "alpha_y": 0.3},
    "ward": {"kd": 0.1, "ks": 0.5, "alpha_x": 0.25, "alpha_y": 0.12},
    "heidrich_seidel": {"kd": 0.1, "ks": 0.5, "s": 30.0},
    "cook_torrance": {"kd": 0.1, "ks": 0.8, "sigma": 0.25, "f0": 0.3},
    "beckmann+beckmann": {"kd": 0.12, "ks": 0.6, "sigma_0": 0.08, "sigma_1": 0.35, "w_0": 0.4, "w_1": 0.6},
    "ggx+blinn_phong": {"kd": 0.1, "ks": 0.7, "alpha_0": 0.1, "n_1": 20.0, "w_0": 0.5, "w_1": 0.5},
}
SHAPE = {name: [k for k in truth if k not in ("kd", "ks")] for name, truth in TRUTHS.items()}


def _data(name, noise=0.01, seed=0, design=DESIGN):
    return data_synth.synthesize(name, TRUTHS[name], design, data_synth.Noise(relative=noise), seed=seed)


def _far(truth):
    """A start far from the truth: roughness ×4 (exponents /4), albedos swapped around."""
    far = {}
    for key, value in truth.items():
        if key.startswith(("sigma", "alpha", "m")):
            far[key] = min(value * 4, 1.5)
        elif key.startswith(("n", "s")):
            far[key] = value / 4
        elif key == "kd":
            far[key] = 0.6
        elif key == "ks":
            far[key] = 0.05
    return far


@pytest.mark.parametrize("far", [False, True], ids=["data_start", "far_start"])
@pytest.mark.parametrize("name", list(TRUTHS))
def test_recovery_within_three_sigma_and_two_percent(name, far):
    truth = TRUTHS[name]
    result = brdffit.fit(_data(name), name, init=_far(truth) if far else None)
    assert result.converged and result.loss == "chi2"
    assert result.statistics["reduced_chi2"] == pytest.approx(1.0, abs=0.1)
    for key in SHAPE[name]:
        value, error = result.values[key], result.stderr[key]
        assert error is not None and error > 0, key
        assert abs(value - truth[key]) < 3 * error, (key, value, error)
        assert abs(value / truth[key] - 1) < 0.02, (key, value)


@pytest.mark.parametrize("name", list(TRUTHS))
def test_noise_free_fit_reaches_rounding_level(name):
    result = brdffit.fit(_data(name, noise=0.0), name, loss="relative")
    relative_rms = np.sqrt(result.statistics["chi2"] / result.statistics["n_values"])
    assert relative_rms < 1e-9, relative_rms
    for key, value in TRUTHS[name].items():
        assert result.values[key] == pytest.approx(value, rel=1e-6), key


def test_rgb_shares_the_lobe_and_fits_each_channel():
    model = brdffit.models.get("ggx", channels=3)
    truth = {"kd_r": 0.3, "kd_g": 0.2, "kd_b": 0.05, "ks_r": 0.9, "ks_g": 0.7, "ks_b": 0.5, "alpha": 0.12}
    data = data_synth.synthesize(model, truth, DESIGN, data_synth.Noise(relative=0.01), seed=3)
    result = brdffit.fit(data, "ggx")
    assert result.model.channels == 3 and result.statistics["n_values"] == 3 * len(data)
    for key, value in truth.items():
        assert abs(result.values[key] - value) < 4 * result.stderr[key], key


def test_fixed_parameters_and_bounds():
    data = _data("cook_torrance")
    fixed = brdffit.fit(data, "cook_torrance", fix={"f0": 0.3})
    assert fixed.values["f0"] == 0.3 and fixed.stderr["f0"] is None and "f0" in fixed.fixed
    assert fixed.statistics["n_free"] == 3 and "f0" not in fixed.covariance_names
    assert "(fixed)" in fixed.report()
    bounded = brdffit.fit(data, "cook_torrance", bounds={"sigma": (0.3, 0.6)})
    assert bounded.values["sigma"] >= 0.3
    assert bounded.at_bound.get("sigma") == "lower" and bounded.stderr["sigma"] is None
    assert "sigma is at its lower bound" in bounded.report()
    # the notebook tables flag them too
    shown = cells(fixed._repr_html_())
    assert shown[shown.index("f0") + 1] == "0.3" and "fixed" in shown[shown.index("f0") : shown.index("f0") + 7]
    shown = cells(bounded._repr_html_())
    assert "at lower bound" in shown[shown.index("sigma") : shown.index("sigma") + 7]


def test_display_rounds_each_value_to_its_stderr():
    """The report, the notebook table and repr() round alike: two digits of the error, the value to match."""
    data = _data("beckmann")
    result = brdffit.fit(data, "beckmann")
    shown = cells(result._repr_html_())
    text = " ".join(result.report().split())
    for name in ("kd", "ks", "sigma"):
        value, error = round_to_error(result.values[name], result.stderr[name])
        row = shown.index(name)
        assert shown[row + 1 : row + 3] == [value, error]
        assert len(error.split(".")[-1].lstrip("0")) == 2 and len(value.split(".")[-1]) == len(error.split(".")[-1])
        assert f"{name}: {value} +/- {error}" in text
        assert f"{name}={value}±{error}" in repr(result)
    assert "reduced χ²" in shown and "Correlations" in result._repr_html_()
    assert repr(result).startswith("<FitResult beckmann: converged") and "\n" not in repr(result)
    # JSON keeps every digit
    assert result.to_dict()["params"]["sigma"]["value"] == result.values["sigma"]
    shown = cells(data._repr_html_())
    assert shown[shown.index("samples") + 1] == str(len(data))
    assert f"<Measurements: {len(data)} mono samples at 6 incidence angle(s)>" == repr(data)


def test_a_metal_drives_kd_to_its_bound_and_it_is_flagged():
    data = data_synth.synthesize(
        "ggx", {"kd": 0.0, "ks": 0.9, "alpha": 0.2}, DESIGN, data_synth.Noise(relative=0.01), seed=1
    )
    result = brdffit.fit(data, "ggx")
    assert result.values["kd"] < 1e-5
    assert result.at_bound == {"kd": "lower"} and result.stderr["kd"] is None
    assert abs(result.values["alpha"] - 0.2) < 3 * result.stderr["alpha"]
    assert result.to_dict()["params"]["kd"]["at_bound"] == "lower"


def test_uncertainty_is_scaled_without_stderr():
    data = _data("beckmann")
    plain = brdffit.Measurements(data.theta_i, data.phi_i, data.theta_o, data.phi_o, data.values)
    result = brdffit.fit(plain, "beckmann")
    assert result.loss == "log" and result.statistics["covariance_scaled"]
    with_stderr = brdffit.fit(data, "beckmann")
    # 1 % noise: relative residuals have rms ≈ 0.01, so the scaled errors match the χ² ones
    assert result.stderr["sigma"] == pytest.approx(with_stderr.stderr["sigma"], rel=0.1)
    assert "scaled by reduced χ²" in result.report()


@pytest.mark.parametrize("loss", ["absolute", "log", "ngan", "low_e1", "low_e2"])
def test_every_loss_recovers_a_clean_lobe(loss):
    result = brdffit.fit(_data("ggx", noise=0.0), "ggx", loss=loss)
    assert result.values["alpha"] == pytest.approx(0.15, rel=1e-6)
    assert result.loss == loss


def test_masks_and_weights_drop_samples():
    data = _data("beckmann")
    masked = brdffit.fit(data, "beckmann", theta_max=60.0, retro_hole=10.0)
    kept = np.sum((data.theta_i <= 60) & (data.theta_o <= 60))
    assert masked.statistics["n_samples"] < kept
    weights = np.where(data.theta_i == 75, 0.0, 1.0)
    weighted = brdffit.Measurements(
        data.theta_i, data.phi_i, data.theta_o, data.phi_o, data.values, data.stderr, weights
    )
    assert brdffit.fit(weighted, "beckmann").statistics["n_samples"] == int(np.sum(data.theta_i != 75))


def test_mixture_labels_are_ordered_and_weights_sum_to_one():
    result = brdffit.fit(_data("beckmann+beckmann"), "beckmann+beckmann")
    assert result.values["sigma_0"] < result.values["sigma_1"]
    assert result.values["w_0"] + result.values["w_1"] == pytest.approx(1.0, abs=1e-12)
    assert result.stderr["w_1"] == pytest.approx(result.stderr["w_0"], rel=1e-6)  # w_1 = 1 − w_0
    assert "w_1" in result.derived
    assert result.starts["agreed"] >= 2


def test_degenerate_pairs_are_flagged():
    # two lobes of nearly the same roughness: weights and roughnesses trade off
    design = data_synth.make_design("hemisphere", theta_i=[0, 30, 60], theta_step=5.0, phi_step=30.0)
    data = data_synth.synthesize(
        "beckmann+beckmann",
        {"sigma_0": 0.2, "sigma_1": 0.23, "w_0": 0.5},
        design,
        data_synth.Noise(relative=0.01),
        seed=0,
    )
    result = brdffit.fit(data, "beckmann+beckmann")
    assert ("sigma_0", "w_0") in [(a, b) for a, b, _ in result.degenerate_pairs]
    assert "nearly degenerate" in result.report()
    # near normal incidence Schlick's F is ≈ f0 everywhere: only ks·f0 is measured, and the solver
    # creeps along that valley: the result says so instead of claiming convergence
    design = data_synth.make_design("in_plane", theta_i=[0, 5, 10], step=2.0, theta_max=25.0)
    data = data_synth.synthesize(
        "cook_torrance",
        {"kd": 0.1, "ks": 0.8, "sigma": 0.2, "f0": 0.3},
        design,
        data_synth.Noise(relative=0.01),
        seed=0,
    )
    result = brdffit.fit(data, "cook_torrance", throw=False)
    assert ("ks", "f0") in [(a, b) for a, b, _ in result.degenerate_pairs]
    assert result.values["sigma"] == pytest.approx(0.2, rel=0.01)


def test_non_convergence_is_a_named_status_and_raised_by_default():
    data = _data("beckmann")
    with pytest.raises(FitError, match="did not converge: (nonlinear_)?max_steps_reached") as info:
        brdffit.fit(data, "beckmann", max_steps=2)
    assert not info.value.result.converged
    result = brdffit.fit(data, "beckmann", max_steps=2, throw=False)
    assert result.statistics["status"].endswith("max_steps_reached") and "max_steps" in result.statistics["message"]
    assert "not converged" in result.report()
    # two steps from the starts leave it far from its minimum: MINUIT's test does not pass it
    assert result.statistics["edm"] > 1.0
    # one step from the minimum itself is the step limit too, and there the test does pass it
    at_minimum = brdffit.fit(data, "beckmann", max_steps=1, init=brdffit.fit(data, "beckmann").values)
    assert at_minimum.statistics["status"] == "converged_by_edm" and at_minimum.statistics["edm"] < 1e-12


@pytest.mark.slow
def test_a_mixture_creeping_at_its_minimum_is_converged_by_edm():
    """The demo's data (two Beckmann lobes) fitted with ggx+ggx: LM reaches its 500-step limit in a
    flat valley; the EDM test calls it converged, and LM run to its own tolerance agrees."""
    from brdffit import demo

    design = data_synth.make_design("hemisphere", **demo.DESIGN)
    data = data_synth.synthesize(demo.TRUTH_MODEL, demo.TRUTH, design, data_synth.Noise(**demo.NOISE), seed=1)
    at_limit = brdffit.fit(data, "ggx+ggx", max_steps=500)  # raises if not converged
    s = at_limit.statistics
    assert s["status"] == "converged_by_edm" and s["steps"] == 500 and s["edm"] < 2e-4
    assert "MINUIT" in s["message"] and at_limit.converged
    full = brdffit.fit(data, "ggx+ggx", max_steps=20_000)
    assert full.statistics["status"] == "successful" and full.statistics["steps"] > 500
    assert s["chi2"] == pytest.approx(full.statistics["chi2"], rel=1e-9)
    for name, value in full.values.items():
        assert abs(at_limit.values[name] - value) < 0.02 * full.stderr[name], name


def test_a_mixture_has_a_larger_step_budget_and_the_demo_s_ggx_ggx_ends_by_lm_s_tolerance():
    """The demo's data, its seed: ggx+ggx needs 642 steps, more than a single lobe's 500, fewer than a
    mixture's 2,000, so it stops by LM's own tolerance (``successful``), not at a step limit."""
    from brdffit import demo
    from brdffit.fitting._solver import DEFAULT_MAX_STEPS, MIXTURE_MAX_STEPS, default_max_steps

    assert default_max_steps(brdffit.models.get("ggx")) == DEFAULT_MAX_STEPS == 500
    assert default_max_steps(brdffit.models.get("ggx+ggx")) == MIXTURE_MAX_STEPS == 2000
    design = data_synth.make_design("hemisphere", **demo.DESIGN)
    data = data_synth.synthesize(demo.TRUTH_MODEL, demo.TRUTH, design, data_synth.Noise(**demo.NOISE), seed=0)
    s = brdffit.fit(data, "ggx+ggx").statistics
    assert s["status"] == "successful" and DEFAULT_MAX_STEPS < s["steps"] < MIXTURE_MAX_STEPS, s
    with pytest.raises(ValueError, match="max_steps must be ≥ 1, not 0"):
        brdffit.fit(data, "ggx", max_steps=0)


def test_model_comparison_ranks_the_truth_first():
    data = _data("ggx_aniso")
    comparison = brdffit.fit(data, ["beckmann", "ggx", "ggx_aniso", "ward"])
    assert comparison.best.model.name == "ggx_aniso"
    ranking = comparison.to_dict()["ranking"]
    assert [r["aic"] for r in ranking] == sorted(r["aic"] for r in ranking)
    assert "ΔAIC" in comparison.table()
    weights = comparison.akaike_weights()
    assert sum(weights.values()) == pytest.approx(1.0) and max(weights, key=weights.get) == "ggx_aniso"
    shown = cells(comparison._repr_html_())
    assert shown[shown.index("1") + 1] == "ggx_aniso" and "Akaike weight" in shown
    assert repr(comparison).startswith("<Comparison of 4 models by AIC: ggx_aniso, ")
    everything = brdffit.fit(data, "all")
    assert set(everything.results) == set(brdffit.models.names())


BAD = [
    (dict(model="beckman"), "unknown model 'beckman'; valid models"),
    (dict(model="ggx", fix={"sigma": 0.1}), "fix: unknown parameter(s) sigma for model ggx"),
    (dict(model="ggx", bounds={"alpha": (0.5, 0.1)}), "lower 0.5 must be below upper 0.1"),
    (dict(model="ggx", bounds={"alpha": (0.0, 0.5)}), "leave the model's range"),
    (dict(model="ggx", fix={"alpha": -1.0}), "alpha = -1 is outside its bounds"),
    (dict(model="ggx", loss="l1"), "unknown loss 'l1'"),
    (dict(model="ggx", multistart=0), "multistart must be ≥ 1"),
    (dict(model="beckmann+ggx+phong", fix={"w_0": 0.2}), "fix all mixture weights or none"),
]


@pytest.mark.parametrize("kwargs,message", BAD)
def test_bad_arguments(kwargs, message):
    with pytest.raises(ValueError, match=None) as info:
        brdffit.fit(_data("ggx"), **kwargs)
    assert message in str(info.value)


def test_bad_data():
    design = data_synth.make_design("in_plane", theta_i=[30], step=20.0, theta_max=60.0)
    few = data_synth.synthesize("ggx", {}, design, seed=0)
    with pytest.raises(ValueError, match="usable samples .* for 3 free parameters"):
        brdffit.fit(few.select(np.arange(len(few)) < 3), "ggx")
    zeros = brdffit.Measurements(few.theta_i, few.phi_i, few.theta_o, few.phi_o, np.zeros(len(few)))
    with pytest.raises(ValueError, match="all usable values are zero"):
        brdffit.fit(zeros, "ggx")
    # a detector kept away from the mirror direction: no specular samples
    theta_o = np.arange(0.0, 20.0, 1.0)
    off = data_synth.Design(np.full(20, 60.0), np.zeros(20), theta_o, np.zeros(20))
    with pytest.raises(ValueError, match="no specular samples: the smallest half-angle θh is 30.0°"):
        brdffit.fit(data_synth.synthesize("ggx", {}, off, seed=0), "ggx")


def test_generic_least_squares_reports_errors():
    import jax.numpy as jnp

    x = np.linspace(0, 1, 50)
    y = 2.0 * np.exp(-3.0 * x)
    result = brdffit.least_squares(lambda b, d: b[0] * jnp.exp(-b[1] * d[0]) - d[1], [1.0, 1.0], (x, y))
    np.testing.assert_allclose(result.x, [2.0, 3.0], rtol=1e-10)
    with pytest.raises(brdffit.ConvergenceError, match="max_steps_reached"):
        brdffit.least_squares(lambda b, d: b[0] * jnp.exp(-b[1] * d[0]) - d[1], [1.0, 1.0], (x, y), max_steps=1)


def test_zero_weight_values_do_not_count_as_degrees_of_freedom():
    # the Ngan metric weights by sqrt(sin θi sin θo): θi = 0 rows carry no weight
    design = data_synth.make_design("in_plane", theta_i=[0, 20, 40, 60], step=2.0, theta_max=80.0, retro_hole=3.0)
    data = data_synth.synthesize("ggx", TRUTHS["ggx"], design, data_synth.Noise(relative=0.01), seed=2)
    result = brdffit.fit(data, "ggx", loss="ngan")
    weighted = int(np.sum((data.theta_i > 0) & (data.theta_o > 0)))
    assert result.statistics["n_values"] == weighted
    assert result.statistics["dof"] == weighted - 3


def test_comparison_rejects_names_no_model_has():
    with pytest.raises(ValueError, match="fix: unknown parameter.*sigmaa"):
        brdffit.fit(_data("ggx"), ["ggx", "beckmann"], fix={"sigmaa": 0.1})
    with pytest.raises(ValueError, match="option.*colour.*none of the models"):
        brdffit.fit(_data("ggx"), ["ggx", "beckmann"], options={"colour": "red"})


def test_measurements_reject_bad_stderr():
    with pytest.raises(ValueError, match="stderr must be finite and > 0"):
        brdffit.Measurements([0], [0], [10], [180], [1.0], [0.0])
