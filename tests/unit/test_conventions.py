"""Roughness conventions: exact round trips, and the stated accuracy of the approximate ones, measured.

The approximate conversions' errors are recomputed here independently of
``brdffit.conventions.measure_error``: with brdffit's own NDF and lobe
functions (not the module's numpy formulas) and the quadrature rules of
``tests/conftest.py`` (a different grading and node count).  Tolerances:
the two quadratures agree to ~1e-6 relative on these smooth integrands, so
1e-3 relative is generous; the stated percentages are rounded to 2–3
significant digits, so they are checked to half a unit of their last digit.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from brdffit import conventions as cv
from brdffit import models
from brdffit.geometry import direction, reflect

from ..conftest import graded_theta_rule, hemisphere_rule

EXACT_PAIRS = [
    (cv.beckmann_sigma_to_alpha, cv.beckmann_alpha_to_sigma),
    (cv.slope_deviation_to_beckmann_sigma, cv.beckmann_sigma_to_slope_deviation),
    (cv.roughness_to_ggx_alpha, cv.ggx_alpha_to_roughness),
    (cv.gaussian_m_to_beckmann_sigma, cv.beckmann_sigma_to_gaussian_m),
    (cv.ward_alpha_to_beckmann_sigma, cv.beckmann_sigma_to_ward_alpha),
    (cv.phong_exponent_to_blinn_phong_exponent, cv.blinn_phong_exponent_to_phong_exponent),
]


@pytest.mark.parametrize("forward,inverse", EXACT_PAIRS, ids=lambda f: getattr(f, "__name__", ""))
def test_round_trip_identity(forward, inverse):
    x = np.geomspace(1e-3, 0.99, 57)
    np.testing.assert_allclose(inverse(forward(x)), x, rtol=1e-15)
    np.testing.assert_allclose(forward(inverse(x)), x, rtol=1e-15)


def test_blinn_phong_round_trip():
    sigma = np.geomspace(1e-3, 1.0, 41)
    n = cv.beckmann_sigma_to_blinn_phong_exponent(sigma)
    np.testing.assert_allclose(cv.blinn_phong_exponent_to_beckmann_sigma(n), sigma, rtol=1e-13)
    assert cv.beckmann_sigma_to_blinn_phong_exponent(1.0) == 0.0
    assert math.isclose(float(cv.beckmann_sigma_to_blinn_phong_exponent(0.1)), 198.0)


def test_exact_values():
    assert float(cv.roughness_to_ggx_alpha(0.5)) == 0.25
    assert math.isclose(float(cv.slope_deviation_to_beckmann_sigma(0.1)), 0.1 * math.sqrt(2.0))
    assert float(cv.beckmann_sigma_to_alpha(0.3)) == 0.3
    # KHR_materials_anisotropy: αt = mix(r², 1, s²) = 0.25·(1 − 0.36) + 0.36, αb = 0.25
    at, ab = cv.gltf_anisotropy_to_alphas(0.5, 0.6)
    assert math.isclose(float(at), 0.52) and float(ab) == 0.25
    # MaterialX roughness_anisotropy: aspect √(1 − 0.75) = 0.5
    ax, ay = cv.materialx_roughness_anisotropy(0.5, 0.75)
    assert math.isclose(float(ax), 0.5) and math.isclose(float(ay), 0.125)


def test_anisotropy_round_trips():
    rng = np.random.default_rng(7)
    r = rng.uniform(0.05, 1.0, 200)
    s = rng.uniform(0.0, 1.0, 200)
    back_r, back_s = cv.alphas_to_gltf_anisotropy(*cv.gltf_anisotropy_to_alphas(r, s))
    np.testing.assert_allclose(back_r, r, rtol=1e-13)
    np.testing.assert_allclose(back_s, s, rtol=1e-9, atol=1e-12)
    a = rng.uniform(0.0, 0.98, 200)
    r2 = rng.uniform(0.1, 0.9, 200)
    ax, ay = cv.materialx_roughness_anisotropy(r2, a)
    keep = ax < 1.0  # the node clamps αx at 1: beyond it the map is not invertible (and is not claimed to be)
    back_r2, back_a = cv.materialx_alphas_to_roughness_anisotropy(ax[keep], ay[keep])
    np.testing.assert_allclose(back_r2, r2[keep], rtol=1e-13)
    np.testing.assert_allclose(back_a, a[keep], rtol=1e-12, atol=1e-13)


@pytest.mark.parametrize(
    "call",
    [
        lambda: cv.beckmann_sigma_to_alpha(-0.1),
        lambda: cv.beckmann_sigma_to_blinn_phong_exponent(1.5),
        lambda: cv.alphas_to_gltf_anisotropy(0.1, 0.2),  # αt < αb: rotate instead
        lambda: cv.alphas_to_gltf_anisotropy(1.5, 0.2),
        lambda: cv.gltf_anisotropy_to_alphas(1.2, 0.5),
        lambda: cv.materialx_alphas_to_roughness_anisotropy(0.9, 0.01),  # ratio 90 > 50
    ],
)
def test_invalid_inputs_raise(call):
    with pytest.raises(ValueError):
        call()


# -- measured accuracy ---------------------------------------------------------------------


def _projected_l1(ndf_a, ndf_b, scale):
    """∫ |Da − Db| (N·h) dω_h / ∫ Db (N·h) dω_h with conftest's graded rule and brdffit's NDFs."""
    theta, w = graded_theta_rule(scale, n_per_panel=64)
    cos = jnp.asarray(np.cos(theta))
    jac = 2.0 * np.pi * np.cos(theta) * np.sin(theta) * w
    a, b = np.asarray(ndf_a(cos)), np.asarray(ndf_b(cos))
    return float(np.sum(np.abs(a - b) * jac) / np.sum(b * jac))


_BP, _BECKMANN, _GAUSSIAN = (jax.jit(f) for f in (models.blinn_phong_ndf, models.beckmann_ndf, models.gaussian_ndf))


def _bp_error(sigma):
    n = float(cv.beckmann_sigma_to_blinn_phong_exponent(sigma))
    return _projected_l1(lambda c: _BP(c, n), lambda c: _BECKMANN(c, sigma), sigma)


def _gaussian_error(m):
    return _projected_l1(lambda c: _GAUSSIAN(c, m), lambda c: _BECKMANN(c, m), m)


@pytest.mark.parametrize("sigma", [0.01, 0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 1.0])
def test_blinn_phong_error_matches_independent_quadrature(sigma):
    assert math.isclose(
        cv.measure_error("blinn_phong_exponent_to_beckmann_sigma", sigma), _bp_error(sigma), rel_tol=1e-3
    )


@pytest.mark.parametrize("m", [0.01, 0.1, 0.2, 0.5, 1.0])
def test_gaussian_error_matches_independent_quadrature(m):
    assert math.isclose(cv.measure_error("gaussian_m_to_beckmann_sigma", m), _gaussian_error(m), rel_tol=1e-3)


def test_stated_blinn_phong_accuracy():
    """'E ≈ 0.54 σ² (≤ 0.55 σ² for σ ≤ 1): 0.54 % at 0.1, 2.1 % at 0.2, 12.5 % at 0.5'; peaks equal."""
    for sigma, stated, digits in ((0.1, 0.0054, 0.00005), (0.2, 0.021, 0.0005), (0.5, 0.125, 0.0005)):
        assert abs(_bp_error(sigma) - stated) <= digits, sigma
    sigmas = np.geomspace(0.01, 1.0, 13)
    ratios = np.array([_bp_error(s) / s**2 for s in sigmas])
    assert np.all(ratios <= 0.55), ratios.max()
    assert np.all(ratios[sigmas <= 0.1] >= 0.53)  # "≈ 0.54 σ²" for small σ: the bound is not loose
    for sigma in sigmas:  # the two D agree exactly at the pole
        n = float(cv.beckmann_sigma_to_blinn_phong_exponent(sigma))
        one = jnp.asarray(1.0)
        assert math.isclose(float(_BP(one, n)), float(_BECKMANN(one, sigma)), rel_tol=1e-12)


def test_stated_gaussian_accuracy():
    """'E ≈ 0.62 σ²: 0.62 % at 0.1, 2.4 % at 0.2, 13 % at 0.5'."""
    for m, stated, digits in ((0.1, 0.0062, 0.00005), (0.2, 0.024, 0.0005), (0.5, 0.13, 0.005)):
        assert abs(_gaussian_error(m) - stated) <= digits, m
    assert abs(_gaussian_error(0.02) / 0.02**2 - 0.62) < 0.01


_LOBES = jax.jit(lambda wi, wo, a: (models.ward_lobe(wi, wo, a, a), models.beckmann_lobe(wi, wo, a)))


def _ward_error_hemisphere(alpha, theta_i_deg):
    """E between Ward and Beckmann lobes over ωo with conftest's hemisphere rule (a different quadrature)."""
    wo, dw = hemisphere_rule(2.0 * alpha, n_phi=128, n_per_panel=32)
    wi = np.broadcast_to(np.asarray(direction(np.radians(theta_i_deg), 0.0)), wo.shape)
    a, b = _LOBES(jnp.asarray(wi), jnp.asarray(wo), alpha)
    a, b = np.asarray(a), np.asarray(b)
    w = dw * wo[:, 2]
    return float(np.sum(np.abs(a - b) * w) / np.sum(b * w))


def test_stated_ward_accuracy():
    """'relative L1 at normal incidence 0.12 % (0.02), 2.9 % (0.1), 10.5 % (0.2)'."""
    for alpha, stated, digits in ((0.02, 0.0012, 0.00005), (0.1, 0.029, 0.0005), (0.2, 0.105, 0.0005)):
        assert abs(_ward_error_hemisphere(alpha, 0.0) - stated) <= digits, alpha
        assert math.isclose(cv.measure_error("ward_alpha_to_beckmann_sigma", alpha), stated, abs_tol=digits)


@pytest.mark.parametrize("theta_i", [0.0, 30.0, 60.0])
def test_ward_is_cos_theta_i_times_beckmann_at_the_mirror(theta_i):
    """The same slope distribution: at the mirror direction (h = N) Ward/Beckmann = cos θi (G → 1 for small α)."""
    alpha = 0.01
    wi = direction(jnp.radians(theta_i), 0.0)
    wo = reflect(wi, jnp.array([0.0, 0.0, 1.0]))
    ward, beckmann = _LOBES(wi, wo, alpha)
    ratio = float(ward / beckmann)
    assert math.isclose(ratio, math.cos(math.radians(theta_i)), rel_tol=1e-9)


def test_exact_conversions_measure_zero_and_starting_values_refuse():
    assert cv.measure_error("roughness_to_ggx_alpha", 0.3) == 0.0
    with pytest.raises(ValueError, match="starting value"):
        cv.measure_error("phong_exponent_to_blinn_phong_exponent", 0.3)


def test_every_conversion_is_documented():
    text = cv.describe()
    for name, c in cv.CONVERSIONS.items():
        assert name in text and c.source and c.formula and c.accuracy
        assert c.accuracy.startswith("exact") == c.exact, name
        assert c.to_dict()["exact"] is c.exact
    assert {c.exact for c in cv.CONVERSIONS.values()} == {True, False}


@pytest.mark.parametrize(
    "lobe,params,expected",
    [
        ("beckmann", {"sigma": 0.2}, (0.2, 0.2)),
        ("ggx", {"alpha": 0.3}, (0.3, 0.3)),
        ("ggx_aniso", {"alpha_x": 0.1, "alpha_y": 0.4}, (0.1, 0.4)),
        ("ward", {"alpha_x": 0.2, "alpha_y": 0.1}, (0.2, 0.1)),
        ("blinn_phong", {"n": 48.0}, (0.2, 0.2)),
        ("phong", {"n": 12.0}, (0.2, 0.2)),
        ("gaussian", {"m": 0.15}, (0.15, 0.15)),
        ("cook_torrance", {"sigma": 0.3, "f0": 0.04}, (0.3, 0.3)),
        ("heidrich_seidel", {"s": 12.0}, (1.0, 0.2)),
    ],
)
def test_equivalent_beckmann_sigma(lobe, params, expected):
    np.testing.assert_allclose(cv.equivalent_beckmann_sigma(lobe, params), expected, rtol=1e-12)
