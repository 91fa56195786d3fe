"""The parameter layout of a fit: how a vector of unbounded coordinates maps to model parameters.

Every free parameter gets an unbounded coordinate (see ``brdffit.params``);
mixture weights are a softmax of K − 1 coordinates.  With ``natural=True`` the
coordinates are the parameters themselves (and w_0 … w_{K−2}): the coordinates
in which the covariance is reported.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache, partial

import jax
import jax.numpy as jnp
import numpy as np

from .._xla import jit
from ..models import Model
from ..params import to_bounded, to_unbounded
from ._residuals import residual_vector


@dataclass(frozen=True)
class Layout:
    """How a parameter vector maps to model parameters (hashable: a jit static argument).

    ``free`` lists (name, transform, lower, upper); with ``natural=True`` every
    transform is the identity and mixture weights are w_0 … w_{K−2} with
    w_{K−1} = 1 − Σ (the coordinates of the covariance).
    """

    model: Model
    free: tuple[tuple[str, str, float, float], ...]
    fixed: tuple[tuple[str, float], ...]
    weights_free: bool
    logarithmic: bool
    natural: bool = False

    @property
    def n_lobes(self) -> int:
        return len(self.model.lobes)

    @property
    def n_free(self) -> int:
        return len(self.free) + (self.n_lobes - 1 if self.weights_free else 0)

    @property
    def weight_coordinates(self) -> tuple[str, ...]:
        return tuple(f"w_{k}" for k in range(self.n_lobes - 1)) if self.weights_free else ()

    def params(self, u) -> dict:
        out = {name: jnp.asarray(value, u.dtype) for name, value in self.fixed}
        for index, (name, kind, lower, upper) in enumerate(self.free):
            out[name] = u[index] if self.natural else to_bounded(kind, u[index], lower, upper)
        if self.weights_free:
            rest = u[len(self.free) :]
            if self.natural:
                weights = jnp.concatenate([rest, 1.0 - jnp.sum(rest, keepdims=True)])
            else:
                weights = jax.nn.softmax(jnp.concatenate([jnp.zeros(1, u.dtype), rest]))
            for k in range(self.n_lobes):
                out[f"w_{k}"] = weights[k]
        return out

    def cache_key(self) -> str:
        """The layout as text that is the same in every process (``Model.cache_key``, then the
        coordinates): part of the name of its stored compiled programs (``brdffit._xla``)."""
        return (
            f"{self.model.cache_key()}|{self.free}|{self.fixed}|{self.weights_free}|{self.logarithmic}|{self.natural}"
        )

    def unbounded(self, values: Mapping[str, float]) -> np.ndarray:
        if self.natural:
            return np.asarray(natural_vector(self, values, xp=np), float)
        u = [to_unbounded(kind, values[name], lower, upper) for name, kind, lower, upper in self.free]
        if self.weights_free:
            weights = np.array([max(values[f"w_{k}"], 1e-12) for k in range(self.n_lobes)])
            u += list(np.log(weights[1:] / weights[0]))
        return np.asarray(u, float)


@partial(jit, static_argnums=0)
def params_at(layout: Layout, u):
    return layout.params(u)


@partial(jit, static_argnums=0)
def jacobian_and_prediction(layout: Layout, q, args):
    """∂r/∂q in natural coordinates and the model's prediction at q, in one call."""
    prediction = layout.model.brdf(layout.params(q), args[0], args[1])
    return jax.jacfwd(_residuals)(q, args, layout), prediction


def natural_vector(layout: Layout, params: Mapping, xp=jnp):
    """The natural coordinates (``Layout.natural``) of the parameter values: the free parameters, then
    w_0 … w_{K−2} (jax-traceable; ``xp=np`` for floats)."""
    entries = [params[name] for name, *_ in layout.free]
    entries += [params[f"w_{k}"] for k in range(layout.n_lobes - 1)] if layout.weights_free else []
    return xp.stack(entries) if entries else xp.zeros(0)


def _residuals(u, args, layout: Layout):
    return residuals_at(layout.params(u), args, layout)


def residuals_at(params, args, layout: Layout):
    """The residual vector at model parameter values ``params`` (jax-traceable; ``args`` as ``as_args()``)."""
    wi, wo, y, factor, offset, slope = args
    prediction = layout.model.brdf_for_fitting(params, wi, wo).reshape(y.shape)
    return residual_vector(prediction, y, factor, offset, slope, layout.logarithmic)


@lru_cache(maxsize=512)
def residual_function(layout: Layout):
    """The residual function of a layout; cached so jit sees one object per layout."""
    return partial(_residuals, layout=layout)
