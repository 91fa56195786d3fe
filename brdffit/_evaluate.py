"""Evaluate models at angles given in degrees, and convert between BRDF conventions."""

from __future__ import annotations

from collections.abc import Mapping
from functools import partial

import jax
import jax.numpy as jnp
import numpy as np

from ._numerics import float64
from ._quadrature import albedo_quadrature
from ._xla import jit
from .geometry import directions_from_degrees
from .models import Model, get
from .models.registry import HORIZON


@partial(jit, static_argnums=0)
def _brdf(model: Model, params, wi, wo):
    return model.brdf(params, wi, wo)


def _resolve(model, params):
    model = get(model) if isinstance(model, str) else model
    values = model.complete(params)
    return model, {k: jnp.asarray(v, jnp.float64) for k, v in values.items()}


@float64
def evaluate(model: Model | str, params: Mapping[str, float], theta_i, phi_i, theta_o, phi_o) -> np.ndarray:
    """f_r in 1/sr at the given angles (degrees; θ from N, φ from X towards Y).

    ``params`` may leave out parameters: their registry defaults are used.
    Returns shape ``broadcast(angles)`` for mono models, ``(..., 3)`` for RGB.

    For example ``evaluate("beckmann", {"sigma": 0.3, "kd": 0.0, "ks": 1.0}, 30, 0, 30, 180)``
    is the lobe at θi = θo = 30° in the plane of incidence, in the mirror direction.
    """
    model, values = _resolve(model, params)
    wi, wo = directions_from_degrees(*np.broadcast_arrays(theta_i, phi_i, theta_o, phi_o))
    return np.asarray(_brdf(model, values, wi, wo))


@partial(jit, static_argnums=0)
def _brdf_over_draws(model: Model, params, wi, wo):
    return jax.vmap(lambda p: model.brdf(p, wi, wo))(params)


@float64
def evaluate_draws(model: Model, draws: Mapping[str, np.ndarray], theta_i, phi_i, theta_o, phi_o) -> np.ndarray:
    """``evaluate`` at D parameter sets in one call: ``draws`` maps names to (D,) arrays; returns (D, …).

    For posterior draws, which lie inside the parameters' support: unlike
    ``evaluate`` it does not check each set.  A parameter left out takes its
    default, and a mixture's last weight, left out, is 1 − (the others).
    """
    count = len(next(iter(draws.values())))
    given = model.with_last_weight({n: np.asarray(v, np.float64) for n, v in draws.items()})
    values = {n: np.broadcast_to(np.asarray(given.get(n, d)), (count,)) for n, d in model.defaults().items()}
    wi, wo = directions_from_degrees(*np.broadcast_arrays(theta_i, phi_i, theta_o, phi_o))
    return np.asarray(_brdf_over_draws(model, {k: jnp.asarray(v) for k, v in values.items()}, wi, wo))


def brdf_to_brdf_cos(brdf, theta):
    """f_r · cos θ (θ in degrees): what a renderer's ``eval`` often returns.

    Radiance per irradiance from a light at θi is f_r · cos θi, and so is
    Mitsuba 3's ``BSDF.eval`` (its ``wo`` argument is the direction to the
    light, brdffit's ωi; tested in ``test_reference_mitsuba.py``).  Pass the
    angle you mean.
    """
    return np.asarray(brdf) * _cos_degrees(theta, np.ndim(brdf))


def brdf_cos_to_brdf(brdf_cos, theta):
    """Inverse of ``brdf_to_brdf_cos``; θ must be below 90°."""
    cos = _cos_degrees(theta, np.ndim(brdf_cos))
    if np.any(cos <= HORIZON):
        raise ValueError("cannot divide by cos θ at or beyond 90°")
    return np.asarray(brdf_cos) / cos


def brdf_to_reflectance_factor(brdf):
    """Reflectance factor R = π f_r: the ratio to a perfect Lambertian reflector."""
    return np.pi * np.asarray(brdf)


def reflectance_factor_to_brdf(factor):
    """f_r = R / π from a reflectance factor."""
    return np.asarray(factor) / np.pi


def _cos_degrees(theta, ndim):
    cos = np.cos(np.deg2rad(np.asarray(theta, float)))
    # RGB values carry a trailing channel axis
    return cos[..., None] if ndim > cos.ndim else cos


@float64
def directional_albedo(model: Model | str, params: Mapping[str, float], theta_i, n_theta=256, n_phi=128) -> np.ndarray:
    """ρ(ωi) = ∫ f_r(ωi, ωo) cos θo dωo for incidence θi (degrees), φi = 0.

    Quadrature over the half vector h (``brdffit._quadrature.albedo_quadrature``:
    Gauss–Legendre in θh with nodes squared towards 0, uniform in φh):
    ωo = reflect(ωi, h) and dωo = 4 |ωi·h| dω_h, which resolves sharp lobes
    that a grid over ωo would miss.  Returns one value per θi (per channel
    for RGB).
    """
    model, values = _resolve(model, params)
    results = []
    for wi, wo, weight in albedo_quadrature(np.deg2rad(np.asarray(theta_i, float)), n_theta, n_phi):
        f = _brdf(model, values, np.broadcast_to(wi, wo.shape), wo)
        results.append(np.asarray(jnp.sum(weight[:, None] * f.reshape(f.shape[0], -1), axis=0)))
    out = np.stack(results)
    return out[:, 0] if model.channels == 1 else out
