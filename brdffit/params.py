"""Parameter specifications: names, bounds, defaults and meaning."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class ParamSpec:
    """One model parameter.

    ``lower``/``upper`` are the physical bounds (inclusive); ``kind`` says how a
    parameter behaves so later stages can choose transforms and priors:
    ``"albedo"`` (kd, ks: ≥ 0), ``"roughness"`` (σ, α, m: larger is rougher),
    ``"exponent"`` (n, s: larger is smoother), ``"fraction"`` (f0, weights in [0, 1]).
    """

    name: str
    default: float
    lower: float
    upper: float
    kind: str
    description: str

    def renamed(self, name: str, default: float | None = None) -> ParamSpec:
        """A copy under another name (mixture components get ``_0``, ``_1``, …)."""
        return ParamSpec(
            name,
            self.default if default is None else default,
            self.lower,
            self.upper,
            self.kind,
            self.description,
        )

    def check(self, value: float) -> None:
        """Raise ``ValueError`` if ``value`` is not finite or outside the bounds."""
        if not math.isfinite(value):
            raise ValueError(f"parameter {self.name} = {value} is not finite")
        if not self.lower <= value <= self.upper:
            raise ValueError(
                f"parameter {self.name} = {value:g} is outside its bounds "
                f"[{self.lower:g}, {self.upper:g}] ({self.description})"
            )

    @property
    def bounds_text(self) -> str:
        upper = "inf" if math.isinf(self.upper) else f"{self.upper:g}"
        return f"[{self.lower:g}, {upper}]"


# -- bounded <-> unbounded transforms --------------------------------------------
#
# The solver works on unbounded coordinates u; each parameter p lives inside
# its bounds through a smooth map chosen from the bounds:
#   [0, ∞)           p = exp(u)                          (log)
#   [lo, ∞), lo > 0  p = lo + exp(u)                     (shifted log)
#   [0, hi]          p = hi · sigmoid(u)                 (logit; ≈ hi·exp(u) near 0, i.e. log-like)
#   [lo, hi], lo > 0 p = exp(log lo + (log hi − log lo) · sigmoid(u))
#                                                        (log-logit: log-like inside, for roughness)
#   fractions        p = lo + (hi − lo) · sigmoid(u)     (logit, f0)
#   (−∞, ∞)          p = u
# Mixture weights use a softmax over K − 1 free logits (lobe 0's logit is 0).


def transform_for(spec: ParamSpec, lower: float, upper: float) -> str:
    """The name of the transform for a parameter with these (possibly user) bounds."""
    if math.isinf(lower) and math.isinf(upper):
        return "identity"
    if math.isinf(upper):
        return "log" if lower == 0 else "shifted_log"
    if spec.kind == "fraction" or lower < 0 or math.isinf(lower):
        return "logit"
    return "logit" if lower == 0 else "log_logit"


def to_bounded(kind: str, u, lower: float, upper: float):
    """p from the unbounded coordinate u (jax-traceable)."""
    # imported here, not at the top: ParamSpec and the model registry load without JAX
    import jax.numpy as _jnp

    if kind == "identity":
        return u
    if kind == "log":
        return _jnp.exp(u)
    if kind == "shifted_log":
        return lower + _jnp.exp(u)
    if kind == "logit":
        return lower + (upper - lower) * _jnp.reciprocal(1.0 + _jnp.exp(-u))
    if kind == "log_logit":
        log_lower, log_upper = math.log(lower), math.log(upper)
        return _jnp.exp(log_lower + (log_upper - log_lower) * _jnp.reciprocal(1.0 + _jnp.exp(-u)))
    raise ValueError(kind)


def to_unbounded(kind: str, p: float, lower: float, upper: float, margin: float = 1e-9) -> float:
    """u from p, with p first moved strictly inside the bounds by ``margin`` (relative)."""
    if kind == "identity":
        return float(p)
    if kind in ("log", "shifted_log"):
        offset = 0.0 if kind == "log" else lower
        return math.log(max(p - offset, margin * max(abs(p), 1.0)))
    if kind == "logit":
        x = (p - lower) / (upper - lower)
    else:
        x = (math.log(p) - math.log(lower)) / (math.log(upper) - math.log(lower)) if p > 0 else 0.0
    x = min(max(x, margin), 1.0 - margin)
    return math.log(x) - math.log1p(-x)
