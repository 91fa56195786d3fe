"""Levenberg–Marquardt through optimistix: the one place brdffit calls a solver.

``least_squares`` is the generic, jitted, float64 entry point (the NIST StRD
tests drive it directly); ``brdffit.fit`` builds BRDF residuals on top of
it and solves several starts in one program (``solve_batch``).  The solver itself
(``_lm.py``: optimistix, lineax, equinox) is imported when a solve is first
traced, so a process that runs a stored export of the solver (the CLI's
cache, ``brdffit/_caches.py``) never imports it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import TYPE_CHECKING, Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .._compat import result_index, result_messages, result_names
from .._numerics import float64
from .._xla import jit

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

DEFAULT_RTOL = 1e-10
DEFAULT_ATOL = 1e-12
DEFAULT_MAX_STEPS = 500
# A mixture that does not match the data (ggx+ggx on two Beckmann lobes) creeps along a flat
# valley: LM's own stop came after 642-16,341 steps on the demo's data (docs/fitting.md).  The
# larger budget lets most such fits stop by LM's tolerance; at the limit the EDM test decides.
MIXTURE_MAX_STEPS = 2000


def default_max_steps(model) -> int:
    """The step limit of a fit of ``model`` when none is given: ``MIXTURE_MAX_STEPS`` for a mixture."""
    return MIXTURE_MAX_STEPS if model.is_mixture else DEFAULT_MAX_STEPS


def status_name(index: int) -> str:
    """The name of an ``optimistix.RESULTS`` index (``"successful"``, ``"max_steps_reached"``, …).

    Index 0 is ``"successful"`` (optimistix's first result, checked in
    ``tests/unit/test_compat.py``): a converged fit needs no import of optimistix.
    """
    if index == 0:
        return "successful"
    names = result_names()
    return names[index] if 0 <= index < len(names) else f"result_{index}"


def status_message(index: int) -> str:
    """optimistix's human message for a result index ('' for success)."""
    if index == 0:
        return ""
    messages = result_messages()
    text = messages[index] if 0 <= index < len(messages) else ""
    return " ".join(text.split())


class Solutions(NamedTuple):
    """What ``solve_batch`` returns, one row per start: the solutions, optimistix's result indices
    (0: converged; see ``status_name``), the steps taken and the costs Σ r²."""

    values: Any
    results: Any
    steps: Any
    costs: Any


def solve_batch(residuals: Callable, starts, args, rtol: float, atol: float, max_steps: int) -> Solutions:
    """Solve ``min ||residuals(u, args)||²`` from each row of ``starts``, one after another.

    Returns the ``Solutions``.  The starts
    go through ``jax.lax.map``, not ``vmap``: a vmapped while loop batches
    every linear solve and runs until its slowest member stops, a larger
    program that on a CPU takes longer to compile and to run than the
    single start's loop repeated (``CHANGELOG.md``, ``benchmarks/bench_compile.py``).
    """
    return Solutions(*_solve_starts(residuals, starts, args, rtol, atol, max_steps))


# a plain tuple out of the program: a stored export (``brdffit/_caches.py``) serialises no NamedTuple
@partial(jit, static_argnums=(0, 3, 4, 5))
def _solve_starts(residuals: Callable, starts, args, rtol: float, atol: float, max_steps: int) -> tuple:
    import optimistix as optx

    from ._lm import levenberg_marquardt

    solver = levenberg_marquardt(rtol, atol)

    def one(start):
        solution = optx.least_squares(residuals, solver, start, args=args, max_steps=max_steps, throw=False)
        r = residuals(solution.value, args)
        return solution.value, result_index(solution.result), solution.stats["num_steps"], jnp.sum(r * r)

    if starts.shape[0] == 1:  # one start (the continuation after the screen, multistart=1): no loop around it
        return tuple(jnp.asarray(a)[None] for a in one(starts[0]))
    return jax.lax.map(one, starts)


@partial(jit, static_argnums=0)
def jacobian(residuals: Callable, x, args):
    """∂r/∂x (forward mode: few parameters, many residuals)."""
    return jax.jacfwd(residuals)(x, args)


def covariance_from_jacobian(jac: np.ndarray, scale: float = 1.0) -> np.ndarray:
    """scale · (JᵀJ)⁻¹ via the SVD of J.

    Parameters that the data do not determine (they load on a singular
    direction of J) get an infinite variance and NaN covariances, so they
    cannot pass for measured.
    """
    _, singular, vt = np.linalg.svd(jac, full_matrices=False)
    if not singular.size:
        return np.zeros((jac.shape[1], jac.shape[1]))
    ok = singular > singular.max() * max(jac.shape) * np.finfo(float).eps
    covariance = scale * (vt[ok].T / singular[ok] ** 2) @ vt[ok]
    undetermined = np.any(np.abs(vt[~ok]) > 1e-8, axis=0)
    covariance[undetermined, :] = np.nan
    covariance[:, undetermined] = np.nan
    covariance[undetermined, undetermined] = np.inf
    return covariance


@dataclass(frozen=True, eq=False, kw_only=True)
class LeastSquaresResult:
    """Solution of a generic least-squares problem, with standard errors."""

    x: np.ndarray
    stderr: np.ndarray
    covariance: np.ndarray
    chi2: float
    dof: int
    steps: int
    status: str
    message: str

    @property
    def converged(self) -> bool:
        return self.status == "successful"


class ConvergenceError(RuntimeError):
    """The solver stopped without converging; ``.result`` holds what it reached."""

    def __init__(self, message: str, result=None):
        super().__init__(message)
        self.result = result


@float64
def least_squares(
    residuals: Callable,
    x0: ArrayLike,
    args: Any = None,
    *,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    max_steps: int = DEFAULT_MAX_STEPS,
    scale_covariance: bool = True,
    throw: bool = True,
) -> LeastSquaresResult:
    """Minimise Σ residuals(x, args)² by Levenberg–Marquardt (optimistix), in float64.

    ``residuals`` must be a jax-traceable function of (x, args) returning a
    vector.  The covariance is (JᵀJ)⁻¹ at the solution, times χ²/dof when
    ``scale_covariance`` (unknown noise scale, as lmfit and NIST do).
    Non-convergence raises ``ConvergenceError`` unless ``throw=False``.

    - ``x0``: the starting point, a number or a (P,) array (made float64).
    - ``args``: passed to ``residuals`` as its second argument: ``None`` or a pytree of arrays
      (each leaf made a float64 array).
    - ``rtol`` / ``atol``: the solver's relative and absolute tolerances (optimistix's
      Levenberg–Marquardt; defaults ``DEFAULT_RTOL``, ``DEFAULT_ATOL``).
    - ``max_steps``: the solver's step limit (default ``DEFAULT_MAX_STEPS``, 500).
    - ``throw``: raise ``ConvergenceError`` (its ``.result`` the ``LeastSquaresResult`` reached)
      when the solver does not converge; else inspect ``.converged``.
    """
    x0 = jnp.atleast_1d(jnp.asarray(x0, jnp.float64))
    args = jax.tree_util.tree_map(lambda a: jnp.asarray(a, jnp.float64), args)
    values, results, steps, costs = solve_batch(residuals, x0[None], args, rtol, atol, max_steps)
    x = values[0]
    jac = np.asarray(jacobian(residuals, x, args))
    chi2 = float(costs[0])
    dof = jac.shape[0] - jac.shape[1]
    scale = chi2 / dof if scale_covariance and dof > 0 else 1.0
    covariance = covariance_from_jacobian(jac, scale)
    index = int(results[0])
    result = LeastSquaresResult(
        x=np.asarray(x),
        stderr=np.sqrt(np.diag(covariance)),
        covariance=covariance,
        chi2=chi2,
        dof=dof,
        steps=int(steps[0]),
        status=status_name(index),
        message=status_message(index),
    )
    if throw and not result.converged:
        raise ConvergenceError(f"least squares did not converge: {result.status}: {result.message}", result)
    return result
