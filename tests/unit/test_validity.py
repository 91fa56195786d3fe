"""Physical validity of a fit and a posterior: energy (against closed forms), reciprocity, positivity."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from scipy.special import roots_legendre

from brdffit.models import get
from brdffit.report.validity import physical_validity, posterior_validity, validity_text, validity_warnings


def test_a_lambertian_surface_has_albedo_kd_at_every_incidence():
    """ks = 0: ρ(θi) = kd exactly (∫ kd/π cos θo dωo = kd)."""
    validity = physical_validity(get("beckmann"), {"kd": 0.37, "ks": 0.0, "sigma": 0.2})
    np.testing.assert_allclose(
        validity["albedo"]["max_over_channels"], 0.37, rtol=1e-4
    )  # the half-vector quadrature, accurate to 4e-5 for a diffuse term
    assert not validity["albedo"]["exceeds_one"] and validity_warnings(validity) == []
    assert validity["nonnegative"]["ok"] and validity["nonnegative"]["min_value"] == pytest.approx(0.37 / np.pi)


def test_an_energy_conserving_lobe_stays_below_one_and_a_bright_fit_is_flagged():
    """A GGX lobe with separable Smith masking loses energy (ρ < 1 for ks = 1, kd = 0); ks = 1.6 with
    kd = 0.5 does not conserve energy, and the warning names the incidence of the largest albedo."""
    model = get("ggx")
    dark = physical_validity(model, {"kd": 0.0, "ks": 1.0, "alpha": 0.3})
    assert 0.5 < dark["albedo"]["max"] < 1.0
    bright = physical_validity(model, {"kd": 0.5, "ks": 1.6, "alpha": 0.3})
    albedo = bright["albedo"]
    assert albedo["exceeds_one"] and albedo["max"] == max(albedo["max_over_channels"])
    (note,) = validity_warnings(bright)
    assert f"> 1 at θi = {albedo['at_theta_i']:g}°" in note
    assert "not energy conserving" in validity_text(bright)


@pytest.mark.parametrize("name", ["phong", "ward", "cook_torrance", "beckmann+ggx"])
def test_reciprocity_is_exact_for_the_reciprocal_models(name):
    model = get(name)
    validity = physical_validity(model, model.defaults())
    assert validity["reciprocity"]["exact"] is model.reciprocal is True
    # measured as well: f(ωi, ωo) and f(ωo, ωi) at 4,096 random pairs agree to rounding
    assert validity["reciprocity"]["max_relative_asymmetry"] < 1e-10


def test_rgb_albedo_is_the_brightest_channel():
    params = {"kd_r": 0.9, "kd_g": 0.2, "kd_b": 0.1, "ks_r": 0.0, "ks_g": 0.0, "ks_b": 0.0, "sigma": 0.2}
    validity = physical_validity(get("beckmann", channels=3), params)
    np.testing.assert_allclose(validity["albedo"]["max_over_channels"], 0.9, rtol=1e-4)


def test_the_probability_that_a_posterior_is_not_energy_conserving():
    """Draws of ks either side of the threshold: the fraction above is the probability (its Monte-Carlo
    stderr stated); a posterior whose draws all conserve energy gives 0."""
    model = get("ggx")
    rng = np.random.default_rng(0)
    ks = np.where(rng.random(400) < 0.3, 1.8, 0.6)  # 30 % of the draws far above ρ = 1
    samples = np.column_stack([np.full(400, 0.3), ks, np.full(400, 0.3)])
    posterior = SimpleNamespace(model=model, samples=samples, sample_names=("kd", "ks", "alpha"), fixed={})
    result = posterior_validity(posterior, draws=100)
    assert result["draws"] == 100
    assert abs(result["p_albedo_above_one"] - 0.3) < 3 * np.sqrt(0.3 * 0.7 / 100)
    assert result["p_stderr"] == pytest.approx(
        np.sqrt(result["p_albedo_above_one"] * (1 - result["p_albedo_above_one"]) / 100)
    )
    posterior.samples = samples[ks < 1.0]
    assert posterior_validity(posterior, draws=50)["p_albedo_above_one"] == 0.0


def test_the_draws_quadrature_is_directional_albedo():
    """The vectorised quadrature over draws equals ``brdffit.directional_albedo`` draw by draw."""
    from brdffit import directional_albedo
    from brdffit.report.validity import _albedo_over_draws

    model = get("beckmann")
    draws = {"kd": np.array([0.1, 0.3]), "ks": np.array([0.5, 1.2]), "sigma": np.array([0.05, 0.4])}
    together = _albedo_over_draws(model, draws, (0.0, 40.0, 80.0))
    for d in range(2):
        one = directional_albedo(model, {k: float(v[d]) for k, v in draws.items()}, (0.0, 40.0, 80.0))
        np.testing.assert_allclose(together[d], one, rtol=1e-10)


@pytest.mark.parametrize("sigma", [0.1, 0.3])
def test_a_normalised_beckmann_lobe_has_the_albedo_of_an_independent_quadrature(sigma):
    """ks = 1, kd = 0, θi = 0: ρ = 2π ∫₀¹ f(θo) μ dμ (μ = cos θo; f does not depend on φo at normal
    incidence), by 4,000-node Gauss–Legendre in μ over ωo: not the half-vector rule of validity.py."""
    import jax

    model = get("beckmann")
    params = {"kd": 0.0, "ks": 1.0, "sigma": sigma}
    nodes, weights = roots_legendre(4000)  # scipy's: numpy's leggauss solves a 4000² eigenproblem
    mu, w = 0.5 * (nodes + 1.0), 0.5 * weights
    wo = np.stack([np.sqrt(1.0 - mu**2), np.zeros_like(mu), mu], axis=1)
    wi = np.broadcast_to([0.0, 0.0, 1.0], wo.shape)
    with jax.enable_x64(True):
        f = np.asarray(model.brdf(params, wi, wo)).reshape(-1)
    expected = 2.0 * np.pi * np.sum(w * f * mu)
    assert 0.8 < expected < 1.0 + 1e-9  # Smith masking loses energy at most: ≈ 1 for a smooth lobe at θi = 0
    albedo = physical_validity(model, params)["albedo"]
    assert albedo["theta_i"][0] == 0.0
    assert albedo["max_over_channels"][0] == pytest.approx(expected, rel=2e-4)
