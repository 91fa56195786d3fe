"""Clamped arithmetic with finite gradients (the double-``where`` trick).

``jnp.where(c, f(x), 0)`` alone is not enough: the gradient of the discarded
branch is still computed and ``0 * inf = nan``.  Each helper first replaces
the argument by a harmless value where it is out of the domain, so both
branches stay finite.
"""

from __future__ import annotations

import jax.numpy as jnp


def positive_power(base, exponent):
    """max(0, base)^exponent, zero (with zero gradient) where base ≤ 0."""
    positive = base > 0
    safe_base = jnp.where(positive, base, 1.0)
    return jnp.where(positive, safe_base**exponent, 0.0)


def safe_sqrt(x):
    """sqrt(max(0, x)) with a finite gradient at and below zero."""
    positive = x > 0
    return jnp.where(positive, jnp.sqrt(jnp.where(positive, x, 1.0)), 0.0)
