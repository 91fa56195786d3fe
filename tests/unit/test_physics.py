"""Physical properties of every model: reciprocity, isotropic limits, energy."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import brdffit
from brdffit import models
from brdffit.models import LOBES
from tests.conftest import ALL_MODELS, hemisphere_rule, random_hemisphere

RECIPROCAL = [name for name in ALL_MODELS if LOBES[name].reciprocal]


def _params(model, **overrides):
    values = model.defaults()
    values.update({"kd": 0.05, "ks": 1.0}, **overrides)
    return values


MASKED = [name for name in ALL_MODELS if dict(LOBES[name].options).get("masking")]
CASES = [(name, {}) for name in ALL_MODELS + ("beckmann+ggx", "ward+blinn_phong+phong")]
CASES += [(name, {"masking": "correlated"}) for name in MASKED + ["beckmann+ggx"]]
CASES += [("heidrich_seidel", {"thread_phi": 40.0})]


def test_every_model_is_reciprocal():
    assert RECIPROCAL == list(ALL_MODELS)


@pytest.mark.parametrize("name,options", CASES)
def test_reciprocity(name, options, rng):
    model = brdffit.models.get(name, **options)
    params = _params(model)
    for key in params:
        if key.startswith("alpha_y"):
            params[key] = 0.45  # anisotropic where the model can be
    ti, pi = random_hemisphere(rng, 2000)
    to, po = random_hemisphere(rng, 2000)
    forward = brdffit.evaluate(model, params, ti, pi, to, po)
    backward = brdffit.evaluate(model, params, to, po, ti, pi)
    np.testing.assert_allclose(forward, backward, rtol=1e-11, atol=1e-300)
    assert np.all(forward > 0)


@pytest.mark.parametrize("masking", ["separable", "correlated"])
def test_ggx_aniso_with_equal_alphas_is_ggx(masking, rng):
    ti, pi = random_hemisphere(rng, 1000)
    to, po = random_hemisphere(rng, 1000)
    aniso = brdffit.evaluate(
        brdffit.models.get("ggx_aniso", masking=masking), {"alpha_x": 0.37, "alpha_y": 0.37}, ti, pi, to, po
    )
    iso = brdffit.evaluate(brdffit.models.get("ggx", masking=masking), {"alpha": 0.37}, ti, pi, to, po)
    np.testing.assert_allclose(aniso, iso, rtol=1e-12)


@pytest.mark.parametrize("name", ["ward", "ggx_aniso"])
def test_equal_alphas_are_rotation_invariant_and_unequal_are_not(name, rng):
    ti, pi = random_hemisphere(rng, 1000)
    to, po = random_hemisphere(rng, 1000)
    turn = 73.0
    iso = {"alpha_x": 0.3, "alpha_y": 0.3}
    np.testing.assert_allclose(
        brdffit.evaluate(name, iso, ti, pi, to, po),
        brdffit.evaluate(name, iso, ti, pi + turn, to, po + turn),
        rtol=1e-12,
    )
    aniso = {"alpha_x": 0.1, "alpha_y": 0.4}
    assert not np.allclose(
        brdffit.evaluate(name, aniso, ti, pi, to, po), brdffit.evaluate(name, aniso, ti, pi + turn, to, po + turn)
    )
    # a quarter turn swaps the roles of αx and αy
    swapped = {"alpha_x": 0.4, "alpha_y": 0.1}
    np.testing.assert_allclose(
        brdffit.evaluate(name, aniso, ti, pi, to, po),
        brdffit.evaluate(name, swapped, ti, pi + 90, to, po + 90),
        rtol=1e-10,
    )


def test_zero_below_the_horizon():
    for name in ALL_MODELS:
        values = brdffit.evaluate(name, {}, [30, 90, 95, 120], [0, 0, 0, 0], [90, 30, 30, 40], [180, 180, 180, 180])
        assert np.all(values == 0), name


def _brute_force_albedo(model, params, theta_i, scale):
    """∫ f cos θo dωo on a direct ωo grid graded around the mirror direction."""
    directions, weights = hemisphere_rule(scale, n_phi=1024, n_per_panel=64)
    # rotate the pole of the rule onto the mirror direction, keep the upper half
    t = np.deg2rad(theta_i)
    mirror = np.array([-np.sin(t), 0.0, np.cos(t)])
    e1 = np.cross([0.0, 1.0, 0.0], mirror)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(mirror, e1)
    lower = directions * [1, 1, -1]  # the whole sphere around the mirror direction
    sphere = np.concatenate([directions, lower])
    w = np.concatenate([weights, weights])
    wo = sphere[:, :1] * e1 + sphere[:, 1:2] * e2 + sphere[:, 2:] * mirror
    keep = wo[:, 2] > 0
    wo, w = wo[keep], w[keep]
    theta_o = np.rad2deg(np.arccos(np.clip(wo[:, 2], -1, 1)))
    phi_o = np.rad2deg(np.arctan2(wo[:, 1], wo[:, 0]))
    f = brdffit.evaluate(model, params, np.full_like(theta_o, theta_i), 0.0, theta_o, phi_o)
    return np.sum(f * wo[:, 2] * w)


@pytest.mark.parametrize(
    "name,params", [("beckmann", {"sigma": 0.4}), ("ggx", {"alpha": 0.25}), ("ward", {"alpha_x": 0.2, "alpha_y": 0.5})]
)
def test_directional_albedo_matches_an_independent_quadrature(name, params):
    params = dict(params, kd=0.0, ks=1.0)
    for theta_i in (0.0, 45.0, 75.0):
        expected = _brute_force_albedo(name, params, theta_i, 0.8 * min(params.get("sigma", 1), 0.25))
        got = float(brdffit.directional_albedo(name, params, theta_i)[0])
        assert got == pytest.approx(expected, rel=2e-4)


PHYSICAL = [(name, spec.roughness) for name, spec in LOBES.items() if spec.physically_based]


@pytest.mark.parametrize("masking", [None, "correlated"])
@pytest.mark.parametrize("name,roughness", PHYSICAL)
def test_directional_albedo_is_at_most_one(name, roughness, masking):
    options = {} if masking is None or name == "cook_torrance" else {"masking": masking}
    model = brdffit.models.get(name, **options)
    incidences = [0.0, 30.0, 60.0, 80.0, 88.0]
    for value in [0.01, 0.05, 0.2, 0.5, 1.0, 2.0]:
        params = {"kd": 0.0, "ks": 1.0, roughness: value}
        if name == "ggx_aniso":
            params["alpha_y"] = min(2.0, 3 * value)
        if name == "cook_torrance":
            params["f0"] = 1.0
        albedo = brdffit.directional_albedo(model, params, incidences, n_theta=384)
        assert np.all(albedo <= 1.0 + 1e-6), (value, albedo)
        assert np.all(albedo > 0.0)


def test_white_furnace_limit_of_a_smooth_beckmann_lobe():
    # σ → 0: G → 1, so the albedo of D G/(4 cos cos) tends to 1 away from grazing
    albedo = brdffit.directional_albedo("beckmann", {"kd": 0, "ks": 1, "sigma": 0.01}, [0, 40, 70])
    np.testing.assert_allclose(albedo, 1.0, atol=5e-4)


def test_height_correlated_masking_keeps_more_energy():
    kwargs = dict(params={"kd": 0, "ks": 1, "alpha": 0.6}, theta_i=[20, 60, 85])
    separable = brdffit.directional_albedo(brdffit.models.get("ggx"), **kwargs)
    correlated = brdffit.directional_albedo(brdffit.models.get("ggx", masking="correlated"), **kwargs)
    assert np.all(correlated > separable)


def test_beckmann_lambda_against_scipy_erfc():
    """Λ(a) = (exp(−a²)/(a√π) − erfc(a))/2 with its hand-written erfc, against scipy's, over a ∈ [1e-4, 8)."""
    from scipy.special import erfc

    sigma = 0.3
    a = np.concatenate([np.logspace(-4, np.log10(7.99), 3000), [0.999999, 1.0, 1.000001]])
    cos_theta = a * sigma / np.sqrt(1.0 + (a * sigma) ** 2)  # cot θ / σ = a
    a = cos_theta / (sigma * np.sqrt(1.0 - cos_theta**2))  # the a that cos θ rounds to
    expected = 0.5 * (np.exp(-a * a) / (a * np.sqrt(np.pi)) - erfc(a))
    with jax.enable_x64(True):
        got = np.asarray(models.beckmann_lambda(jnp.asarray(cos_theta), sigma))
        beyond = np.asarray(models.beckmann_lambda(jnp.asarray([0.9999, 1.0]), sigma))  # a > 8: Λ < 1e-30
    # the two terms cancel (to Λ ≈ exp(−a²)/(4a³√π) for large a): the relative error grows as 2a² ε
    relative = np.abs(got / expected - 1.0)
    bound = 1e-15 * (5 + 2 * a**2)
    assert np.all(relative <= bound), (a[np.argmax(relative / bound)], np.max(relative / bound))
    np.testing.assert_array_equal(beyond, 0.0)


def test_beckmann_lambda_derivative_is_the_analytic_one():
    """dΛ/dσ through Λ's custom JVP equals central differences and −exp(−a²)/(2√π a²) · da/dσ, a = cot θ/σ."""
    cos_theta = np.array([0.05, 0.3, 0.6, 0.9, 0.97])
    with jax.enable_x64(True):
        for sigma in (0.05, 0.3, 1.2):
            grad = jax.vmap(jax.grad(models.beckmann_lambda, argnums=1), (0, None))(jnp.asarray(cos_theta), sigma)
            step = 1e-6 * sigma
            central = (
                np.asarray(models.beckmann_lambda(jnp.asarray(cos_theta), sigma + step))
                - np.asarray(models.beckmann_lambda(jnp.asarray(cos_theta), sigma - step))
            ) / (2 * step)
            a = cos_theta / np.sqrt(1 - cos_theta**2) / sigma
            analytic = np.where(a < 8, -np.exp(-a * a) / (2 * np.sqrt(np.pi) * a * a) * (-a / sigma), 0.0)
            np.testing.assert_allclose(np.asarray(grad), analytic, rtol=1e-12, atol=1e-300)
            np.testing.assert_allclose(np.asarray(grad), central, rtol=1e-6, atol=1e-12)
