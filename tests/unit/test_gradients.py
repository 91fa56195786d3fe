"""Differentiability: jax.grad against finite differences, and no NaN anywhere.

Fitting needs finite gradients everywhere a solver can wander: at the clamps
(max(0, ·)), at grazing angles, below the horizon and at degenerate
configurations (H = N, L = V, L along the thread).
"""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import brdffit
from brdffit import _xla  # _xla.jit: compiled with the XLA options of the fitter's own programs
from brdffit.geometry import direction
from tests.conftest import ALL_MODELS

MODELS = list(ALL_MODELS) + ["beckmann+beckmann", "ggx+blinn_phong"]


def _model(name, channels=1):
    return brdffit.models.get(name, channels=channels)


def _interior_params(model):
    params = model.defaults()
    for key in params:
        if key.startswith("alpha_y"):
            params[key] *= 1.7
    return {k: jnp.asarray(v, jnp.float64) for k, v in params.items()}


@pytest.mark.parametrize("channels", [1, 3])
@pytest.mark.parametrize("name", MODELS)
def test_grad_matches_central_differences(name, channels, rng):
    model = _model(name, channels)
    params = _interior_params(model)
    n = 64
    theta_i, theta_o = np.deg2rad(rng.uniform(5, 80, n)), np.deg2rad(rng.uniform(5, 80, n))
    phi_i, phi_o = rng.uniform(0, 2 * np.pi, n), rng.uniform(0, 2 * np.pi, n)
    # put half of the pairs near the specular direction, where the lobe matters
    phi_o[: n // 2] = phi_i[: n // 2] + np.pi + rng.normal(0, 0.1, n // 2)
    theta_o[: n // 2] = theta_i[: n // 2] + rng.normal(0, 0.1, n // 2)
    wi, wo = direction(theta_i, phi_i), direction(theta_o, phi_o)

    def log_sum(p):
        return jnp.sum(jnp.log1p(model.brdf(p, wi, wo)))

    # one compilation for the gradient and every evaluation below (the value of value_and_grad)
    value_and_grad = _xla.jit(jax.value_and_grad(log_sum))
    _, grads = value_and_grad(params)
    for key, value in params.items():
        step = 1e-6 * max(abs(float(value)), 1e-3)
        plus = dict(params, **{key: value + step})
        minus = dict(params, **{key: value - step})
        numeric = (float(value_and_grad(plus)[0]) - float(value_and_grad(minus)[0])) / (2 * step)
        assert float(grads[key]) == pytest.approx(numeric, rel=2e-6, abs=1e-8), key


def _hard_directions(rng, n):
    """Random directions over the whole sphere plus the degenerate cases."""
    v = rng.normal(size=(n, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    w = rng.normal(size=(n, 3))
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    # a quarter of the pairs are grazing: z in [-1e-6, 1e-6]
    q = n // 4
    v[:q, 2] = rng.uniform(-1e-6, 1e-6, q)
    v[:q] /= np.linalg.norm(v[:q], axis=1, keepdims=True)
    special_i, special_o = [], []
    up, x, y = np.array([0, 0, 1.0]), np.array([1.0, 0, 0]), np.array([0, 1.0, 0])
    horizon = np.array([np.cos(0.3), np.sin(0.3), 0.0])
    for a, b in [
        (up, up),
        (x, up),
        (up, x),
        (horizon, horizon),
        (horizon, -horizon),
        (x, -x),
        (x, x),
        (up, -up),
        (y, up),
        (np.array([0.6, 0, 0.8]), np.array([-0.6, 0, 0.8])),
        (np.array([0.6, 0, 0.8]), np.array([0.6, 0, 0.8])),
        (np.array([1, 0, 1e-15]) / 1.0, up),
    ]:
        special_i.append(a)
        special_o.append(b)
    return np.concatenate([v, special_i]), np.concatenate([w, special_o])


EXTREMES = {
    "lower": lambda p: p.lower if p.lower > 0 or p.kind != "exponent" else 0.0,
    "default": lambda p: p.default,
    "upper": lambda p: p.upper if np.isfinite(p.upper) else 1e3,
}


@pytest.mark.parametrize("where", list(EXTREMES))
@pytest.mark.parametrize("name", MODELS)
def test_no_nan_in_values_or_gradients(name, where, rng):
    model = _model(name)
    params = {p.name: jnp.asarray(EXTREMES[where](p), jnp.float64) for p in model.param_specs}
    wi, wo = _hard_directions(rng, 100_000 if where == "default" else 20_000)
    wi, wo = jnp.asarray(wi), jnp.asarray(wo)

    # one compiled program for the values and both gradients: one compilation, not three
    @_xla.jit
    def values_and_gradients(params, wi, wo):
        per_sample = jax.vmap(jax.grad(lambda p, a, b: model.brdf(p, a, b)), in_axes=(None, 0, 0))
        directional = jax.vmap(jax.grad(lambda a, b: model.brdf(params, a, b), argnums=(0, 1)))
        return model.brdf(params, wi, wo), per_sample(params, wi, wo), directional(wi, wo)

    value, grads, direction_grads = values_and_gradients(params, wi, wo)
    assert np.all(np.isfinite(np.asarray(value)))
    below = (np.asarray(wi[:, 2]) <= 0) | (np.asarray(wo[:, 2]) <= 0)
    assert np.all(np.asarray(value)[below] == 0)
    for key, g in grads.items():
        assert np.all(np.isfinite(np.asarray(g))), key
    for g in direction_grads:
        assert np.all(np.isfinite(np.asarray(g)))


def test_models_jit_and_vmap_over_parameters():
    model = brdffit.models.get("ggx")
    wi, wo = (
        direction(jnp.array([0.3, 0.6]), jnp.array([0.0, 0.0])),
        direction(jnp.array([0.3, 0.5]), jnp.array([np.pi, np.pi])),
    )
    alphas = jnp.linspace(0.05, 1.0, 7)
    batched = jax.jit(jax.vmap(lambda a: model.brdf({"kd": 0.1, "ks": 1.0, "alpha": a}, wi, wo)))(alphas)
    one = [model.brdf({"kd": 0.1, "ks": 1.0, "alpha": a}, wi, wo) for a in alphas]
    np.testing.assert_allclose(np.asarray(batched), np.asarray(jnp.stack(one)), rtol=1e-13)


@pytest.mark.parametrize("name, channels", [(name, 1) for name in MODELS] + [("ggx", 3), ("beckmann+beckmann", 3)])
def test_fitting_path_has_the_same_values_and_derivatives(name, channels, rng):
    """brdf_for_fitting (the custom_jvp the fitter uses) equals brdf: values, Jacobians in the parameters
    (forward and reverse mode) and derivatives in the directions (its fallback rule)."""
    model = _model(name, channels)
    params = _interior_params(model)
    n = 32
    theta_i, theta_o = np.deg2rad(rng.uniform(5, 80, n)), np.deg2rad(rng.uniform(5, 80, n))
    phi_i, phi_o = rng.uniform(0, 2 * np.pi, n), rng.uniform(0, 2 * np.pi, n)
    phi_o[: n // 2] = phi_i[: n // 2] + np.pi + rng.normal(0, 0.1, n // 2)
    wi, wo = direction(theta_i, phi_i), direction(theta_o, phi_o)

    # one compiled program for every comparison below: one compilation, not one per transform
    @_xla.jit
    def both_paths(params, wi, wo):
        values = model.brdf_for_fitting(params, wi, wo), model.brdf(params, wi, wo)
        jacobians = [
            (
                transform(lambda p: model.brdf_for_fitting(p, wi, wo))(params),
                transform(lambda p: model.brdf(p, wi, wo))(params),
            )
            for transform in (jax.jacfwd, jax.jacrev)
        ]
        directional = (
            jax.jacfwd(lambda a: model.brdf_for_fitting(params, a, wo))(wi),
            jax.jacfwd(lambda a: model.brdf(params, a, wo))(wi),
        )
        return values, jacobians, directional

    (fast, slow), jacobians, (fast_direction, slow_direction) = both_paths(params, wi, wo)
    np.testing.assert_allclose(fast, slow, rtol=1e-14)
    for fast, slow in jacobians:
        for key in params:
            np.testing.assert_allclose(fast[key], slow[key], rtol=1e-10, atol=1e-12, err_msg=key)
    np.testing.assert_allclose(fast_direction, slow_direction, rtol=1e-10, atol=1e-12)
