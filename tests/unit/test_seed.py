"""The seed document's worked numbers, reproduced through the public API."""

import jax.numpy as jnp
import numpy as np
import pytest

import brdffit
from brdffit import seed

# the seed's example vectors: N = +y
NORMAL = jnp.array([0.0, 1.0, 0.0])
EYE = jnp.array([np.sqrt(3) / 2, 0.5, 0.0])
LIGHT = jnp.array([-0.6, 0.8, 0.0])


def test_phong_worked_example_with_the_sign_fixed():
    # seed: (L·R)^3 = 0.9196^3 = 0.7777 once R = 2N(N·E) − E (its text drops the sign)
    k = float(seed.phong_kspec(LIGHT, EYE, NORMAL, 3.0))
    assert k == pytest.approx(0.7777, abs=5e-5)
    assert k == pytest.approx((0.6 * np.sqrt(3) / 2 + 0.4) ** 3, rel=1e-14)


def test_blinn_phong_unnormalised_half_vector():
    k = float(seed.blinn_phong_kspec(LIGHT, EYE, NORMAL, 3.0, normalize_half=False))
    assert k == pytest.approx(0.274625, rel=1e-14)  # 0.65^3 exactly


def test_blinn_phong_normalised_half_vector():
    # the seed prints 0.940332 after rounding H; the exact value is 0.9403213…
    k = float(seed.blinn_phong_kspec(LIGHT, EYE, NORMAL, 3.0))
    assert k == pytest.approx(0.9403213, abs=5e-8)
    half = np.array([-0.6 + np.sqrt(3) / 2, 1.3, 0.0])
    assert k == pytest.approx((half[1] / np.linalg.norm(half)) ** 3, rel=1e-14)


def _unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def test_heidrich_seidel_closed_form_equals_explicit_construction(rng):
    normal = jnp.array([0.0, 0.0, 1.0])
    thread = jnp.array(_unit([1.0, 0.3, 0.2]))  # not in the tangent plane: T is its projection
    tangent = np.asarray(seed.heidrich_seidel_frame(jnp.array([0.0, 0, 1]), normal, thread)[0])
    lights = _unit(rng.normal(size=(500, 3)) + [0, 0, 1.5])
    # V in the plane of L and T: there the seed's P (facing L) is the optimal fibre normal
    lt = lights @ tangent
    perp = _unit(lights - lt[:, None] * tangent)
    angle = rng.uniform(0, np.pi, 500)
    views = np.cos(angle)[:, None] * tangent + np.sin(angle)[:, None] * perp
    closed = np.asarray(seed.heidrich_seidel_kspec(jnp.array(lights), jnp.array(views), normal, thread, 7.0))
    explicit = np.asarray(seed.heidrich_seidel_kspec_explicit(jnp.array(lights), jnp.array(views), normal, thread, 7.0))
    active = views[:, 2] > 0
    assert active.sum() > 100
    np.testing.assert_allclose(closed[active], explicit[active], rtol=1e-10, atol=1e-14)
    # k_diff = L·P = sqrt(1 − (L·T)²)
    _, fibre, _ = seed.heidrich_seidel_frame(jnp.array(lights), normal, thread)
    np.testing.assert_allclose(
        np.asarray(seed.heidrich_seidel_kdiff(jnp.array(lights), normal, thread)),
        np.sum(lights * np.asarray(fibre), axis=-1),
        rtol=1e-12,
    )


def test_heidrich_seidel_closed_form_is_the_best_fibre_normal(rng):
    # in general (V off the L–T plane) the closed form is max over fibre normals of (V·R)^s
    for _ in range(20):
        light, view = _unit(rng.normal(size=3) + [0, 0, 1.2]), _unit(rng.normal(size=3) + [0, 0, 1.2])
        angles = np.linspace(0, 2 * np.pi, 20001)
        fibre_normals = np.stack([np.zeros_like(angles), np.cos(angles), np.sin(angles)], axis=-1)
        mirrored = 2 * (fibre_normals @ light)[:, None] * fibre_normals - light
        best = np.max(mirrored @ view)
        closed = np.sqrt(1 - light[0] ** 2) * np.sqrt(1 - view[0] ** 2) - light[0] * view[0]
        assert closed == pytest.approx(best, abs=1e-7)


def test_heidrich_seidel_model_matches_seed_function(rng):
    from tests.conftest import random_hemisphere

    ti, pi = random_hemisphere(rng, 400)
    to, po = random_hemisphere(rng, 400)
    model = brdffit.models.get("heidrich_seidel", thread_phi=30.0)
    values = brdffit.evaluate(model, {"kd": 0.0, "ks": 1.0, "s": 12.0}, ti, pi, to, po)
    wi, wo = brdffit.geometry.directions_from_degrees(ti, pi, to, po)
    thread = jnp.array([np.cos(np.pi / 6), np.sin(np.pi / 6), 0.0])
    reference = seed.heidrich_seidel_kspec(wi, wo, jnp.array([0.0, 0, 1]), thread, 12.0)
    np.testing.assert_allclose(values, np.asarray(reference), rtol=1e-12, atol=1e-300)
    assert np.count_nonzero(values) > 50


def test_ward_seed_form_is_the_near_peak_limit_of_the_model():
    # the seed's exponent −2(...)/(1 + H·N) agrees with −tan²θh(...) only as H → N
    params = {"kd": 0.0, "ks": 1.0, "alpha_x": 0.1, "alpha_y": 0.25}
    normal, x, y = jnp.array([0.0, 0, 1]), jnp.array([1.0, 0, 0]), jnp.array([0.0, 1, 0])
    ratios = []
    for offset in (0.5, 2.0, 8.0, 20.0):
        ti, pi, to, po = 40.0, 10.0, 40.0 + offset, 190.0
        model = float(brdffit.evaluate("ward", params, ti, pi, to, po))
        wi, wo = brdffit.geometry.directions_from_degrees(ti, pi, to, po)
        seed_value = float(seed.ward_kspec(wi, wo, normal, x, y, 0.1, 0.25)) / float(wi[2])  # drop its N·L
        ratios.append(seed_value / model)
    assert abs(ratios[0] - 1) < 1e-3
    assert abs(ratios[-1] - 1) > 10 * abs(ratios[0] - 1)


def test_cook_torrance_model_is_the_seed_form_times_pi_over_4(rng):
    from tests.conftest import random_hemisphere

    ti, pi = random_hemisphere(rng, 300)
    to, po = random_hemisphere(rng, 300)
    values = brdffit.evaluate("cook_torrance", {"kd": 0, "ks": 1, "sigma": 0.3, "f0": 0.2}, ti, pi, to, po)
    wi, wo = brdffit.geometry.directions_from_degrees(ti, pi, to, po)
    seed_values = np.asarray(seed.cook_torrance_kspec(wi, wo, jnp.array([0.0, 0, 1]), 0.3, 0.2))
    np.testing.assert_allclose(values, seed_values * np.pi / 4, rtol=1e-12)


def test_beckmann_and_gaussian_seed_kspec_match_model_ndfs():
    normal = jnp.array([0.0, 0, 1])
    wi, wo = brdffit.geometry.directions_from_degrees(30.0, 0.0, 50.0, 170.0)
    h = brdffit.geometry.half_vector(wi, wo)
    assert float(seed.beckmann_kspec(wi, wo, normal, 0.3)) == pytest.approx(
        float(brdffit.models.beckmann_ndf(h[2], 0.3)), rel=1e-14
    )
    angle = np.arccos(float(h[2]))
    assert float(seed.gaussian_kspec(wi, wo, normal, 0.2)) == pytest.approx(np.exp(-((angle / 0.2) ** 2)), rel=1e-12)
