"""Float64 numerics without touching the caller's global JAX configuration.

brdffit needs double precision (standard errors, normalisation integrals and
sharp lobes lose digits in float32), but setting ``jax_enable_x64`` on import
would silently change the dtype of every other JAX computation in the user's
process.  Instead every public entry point that computes runs inside
``jax.enable_x64(True)``, a context manager that is local to the call (and to
the thread).  The pure model functions in ``brdffit.models`` follow the
caller's setting, so they can also be used inside a user's own float32 code.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import TypeVar

import jax
import numpy as np

F = TypeVar("F", bound=Callable)


def float64(function: F) -> F:
    """Decorate ``function`` so that it runs with 64-bit JAX types enabled."""

    @functools.wraps(function)
    def wrapper(*args, **kwargs):
        with jax.enable_x64(True):
            return function(*args, **kwargs)

    return wrapper  # type: ignore[return-value]


def as_float64(x) -> np.ndarray:
    """``x`` as a float64 numpy array (a copy only when needed)."""
    return np.asarray(x, dtype=np.float64)
