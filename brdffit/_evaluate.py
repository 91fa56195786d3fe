"""Evaluate models at angles given in degrees, and convert between BRDF conventions."""

from __future__ import annotations

from collections.abc import Mapping
from functools import partial
from typing import TYPE_CHECKING

import jax
import jax.numpy as jnp
import numpy as np

from ._numerics import float64
from ._quadrature import albedo_quadrature
from ._xla import jit
from .geometry import directions_from_degrees
from .models import Model, get
from .models.registry import HORIZON

if TYPE_CHECKING:
    from numpy.typing import ArrayLike


@partial(jit, static_argnums=0)
def _brdf(model: Model, params, wi, wo):
    return model.brdf(params, wi, wo)


def _resolve(model, params):
    model = get(model) if isinstance(model, str) else model
    values = model.complete(params)
    return model, {k: jnp.asarray(v, jnp.float64) for k, v in values.items()}


@float64
def evaluate(
    model: Model | str,
    params: Mapping[str, float],
    theta_i: ArrayLike,
    phi_i: ArrayLike,
    theta_o: ArrayLike,
    phi_o: ArrayLike,
) -> np.ndarray:
    """f_r in 1/sr at the given angles (degrees; θ from N, φ from X towards Y).

    Returns shape ``broadcast(angles)`` for mono models, ``(..., C)`` for C
    channels (3 for RGB).

    - ``model``: a ``Model``, or a registry name (``"beckmann"``, ``"ggx+blinn_phong"``),
      which is the mono model (for RGB pass ``brdffit.models.get(name, channels=3)``).
    - ``params``: parameter values by name, checked against the model's bounds; those left out
      take their registry defaults (``Model.complete``).
    - ``theta_i``, ``phi_i``: the direction of incidence ωi, degrees.
    - ``theta_o``, ``phi_o``: the direction of reflection ωo, degrees.  The four angles broadcast
      against each other.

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


def brdf_to_brdf_cos(brdf: ArrayLike, theta: ArrayLike) -> np.ndarray:
    """f_r · cos θ (θ in degrees): what a renderer's ``eval`` often returns.

    Radiance per irradiance from a light at θi is f_r · cos θi, and so is
    Mitsuba 3's ``BSDF.eval`` (its ``wo`` argument is the direction to the
    light, brdffit's ωi; tested in ``test_reference_mitsuba.py``).  Pass the
    angle you mean.

    - ``brdf``: f_r in 1/sr, shape (...) or, with a trailing channel axis, (..., C).
    - ``theta``: the zenith angle θ in degrees, broadcasting against ``brdf`` without its channel axis.
    """
    return np.asarray(brdf) * _cos_degrees(theta, np.ndim(brdf))


def brdf_cos_to_brdf(brdf_cos: ArrayLike, theta: ArrayLike) -> np.ndarray:
    """Inverse of ``brdf_to_brdf_cos``; θ must be below 90° (else ``ValueError``).

    - ``brdf_cos``: f_r · cos θ in 1/sr, shape (...) or, with a trailing channel axis, (..., C).
    - ``theta``: the zenith angle θ in degrees, broadcasting against ``brdf_cos`` without its channel axis.
    """
    cos = _cos_degrees(theta, np.ndim(brdf_cos))
    if np.any(cos <= HORIZON):
        raise ValueError("cannot divide by cos θ at or beyond 90°")
    return np.asarray(brdf_cos) / cos


def brdf_to_reflectance_factor(brdf: ArrayLike) -> np.ndarray:
    """Reflectance factor R = π f_r: the ratio to a perfect Lambertian reflector.

    - ``brdf``: f_r in 1/sr, any shape; R (dimensionless) has the same shape.
    """
    return np.pi * np.asarray(brdf)


def reflectance_factor_to_brdf(factor: ArrayLike) -> np.ndarray:
    """f_r = R / π in 1/sr from a reflectance factor.

    - ``factor``: the reflectance factor R (dimensionless), any shape; f_r has the same shape.
    """
    return np.asarray(factor) / np.pi


def _cos_degrees(theta, ndim):
    cos = np.cos(np.deg2rad(np.asarray(theta, float)))
    # RGB values carry a trailing channel axis
    return cos[..., None] if ndim > cos.ndim else cos


@float64
def directional_albedo(
    model: Model | str, params: Mapping[str, float], theta_i: ArrayLike, n_theta: int = 256, n_phi: int = 128
) -> np.ndarray:
    """ρ(ωi) = ∫ f_r(ωi, ωo) cos θo dωo for incidence θi (degrees), φi = 0.

    Quadrature over the half vector h (``brdffit._quadrature.albedo_quadrature``:
    Gauss–Legendre in θh with nodes squared towards 0, uniform in φh):
    ωo = reflect(ωi, h) and dωo = 4 |ωi·h| dω_h, which resolves sharp lobes
    that a grid over ωo would miss.  Returns one value per θi, shape (T,),
    or (T, C) for C channels (3 for RGB).

    - ``model``: a ``Model``, or a registry name (the mono model), as in ``brdffit.evaluate``.
    - ``params``: parameter values by name; those left out take their registry defaults (``Model.complete``).
    - ``theta_i``: the incidence zenith angle(s) in degrees, a number or a (T,) array.
    - ``n_theta``: Gauss–Legendre nodes in θh (default 256).
    - ``n_phi``: uniformly spaced azimuths φh (default 128); the rule has ``n_theta`` · ``n_phi`` nodes.
    """
    model, values = _resolve(model, params)
    results = []
    for wi, wo, weight in albedo_quadrature(np.deg2rad(np.asarray(theta_i, float)), n_theta, n_phi):
        f = _brdf(model, values, np.broadcast_to(wi, wo.shape), wo)
        results.append(np.asarray(jnp.sum(weight[:, None] * f.reshape(f.shape[0], -1), axis=0)))
    out = np.stack(results)
    return out[:, 0] if model.channels == 1 else out
