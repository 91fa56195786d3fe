"""Levenberg–Marquardt through optimistix: the one place brdffit calls a solver.

``least_squares`` is the generic, jitted, float64 entry point (the NIST StRD
tests drive it directly); ``brdffit.fit`` builds BRDF residuals on top of
it and solves many starts at once with ``vmap``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial

import equinox as eqx
import jax
import jax.flatten_util
import jax.numpy as jnp
import jax.scipy as jsp
import lineax as lx
import numpy as np
import optimistix as optx

from .._compat import result_index, result_messages, result_names
from .._numerics import float64

DEFAULT_RTOL = 1e-10
DEFAULT_ATOL = 1e-12
DEFAULT_MAX_STEPS = 500


def status_name(index: int) -> str:
    """The name of an ``optimistix.RESULTS`` index (``"successful"``, ``"max_steps_reached"``, …)."""
    names = result_names()
    return names[index] if 0 <= index < len(names) else f"result_{index}"


def status_message(index: int) -> str:
    """optimistix's human message for a result index ('' for success)."""
    messages = result_messages()
    text = messages[index] if 0 <= index < len(messages) else ""
    return " ".join(text.split())


def levenberg_marquardt(rtol: float, atol: float) -> optx.LevenbergMarquardt:
    """optimistix's Levenberg–Marquardt as brdffit uses it.

    - Cholesky on the normal equations (JᵀJ + λI, positive definite for λ > 0):
      faster than QR on tall Jacobians, and it does not deadlock when
      sharded over devices, as batched LAPACK QR did on two CPU devices.  It is
      ``NormalCholesky``, which also runs inside ``shard_map``.
    - A step that changes the loss only at rounding level is accepted (see
      ``_RoundingTolerantTrustRegion``).
    """
    solver = optx.LevenbergMarquardt(rtol=rtol, atol=atol, linear_solver=NormalCholesky())
    return eqx.tree_at(lambda s: s.search, solver, _RoundingTolerantTrustRegion())


class NormalCholesky(lx.AbstractLinearSolver):
    """Least squares min ‖A x − b‖ by Cholesky on the normal equations AᵀA x = Aᵀb.

    What ``lineax.Normal(lineax.Cholesky())`` computes, on the materialised
    matrix A (LM's damped [J; √λ I], a few columns).  lineax's own wrapper
    composes Aᵀ with A as operators and checks that their structures match;
    inside ``jax.shard_map`` one structure carries the mesh's sharding and
    the other does not, so the check fails ("Incompatible linear operator
    structures").  Working on the matrix avoids it, and lets one compiled
    LM program run on every device (``brdffit.fit_batch``).  Not
    transposable: LM's solves are not differentiated.
    """

    def init(self, operator, options):
        del options
        matrix = lx.materialise(operator).as_matrix()
        factor, _ = jsp.linalg.cho_factor(matrix.T @ matrix)
        template = jax.tree_util.tree_map(lambda s: jnp.zeros(s.shape, s.dtype), operator.in_structure())
        return matrix, factor, template

    def compute(self, state, vector, options):
        del options
        matrix, factor, template = state
        flat, _ = jax.flatten_util.ravel_pytree(vector)  # the rows of as_matrix(), in the same order
        solution = jsp.linalg.cho_solve((factor, False), matrix.T @ flat)
        return jax.flatten_util.ravel_pytree(template)[1](solution), lx.RESULTS.successful, {}

    def transpose(self, state, options):
        raise NotImplementedError("NormalCholesky solves are not transposed (LM's steps are not differentiated)")

    def conj(self, state, options):
        raise NotImplementedError("NormalCholesky solves are real")

    def assume_full_rank(self):
        return True


ROUNDING_EPS = 500  # |Δ Σr²| ≤ 500 ε Σr² is rounding noise (ε of the loss's dtype: 1.1e-13 in float64)


class _RoundingTolerantTrustRegion(optx.ClassicalTrustRegion):
    """optimistix's classical trust region, accepting steps whose loss change is rounding noise.

    At a converged minimum the next Gauss–Newton step changes Σr² by ~1e-16
    relative, up or down at random.  The classical rule rejects an increase,
    shrinks the region by 4 and tries again, about 20 times, before the
    step-size test can end the solve: in a vmapped batch those steps held
    every problem of the chunk.  Accepting a step whose |Δ Σr²| ≤ 500 ε Σr²
    lets the step-size test see the tiny step at once; real increases are
    still rejected.
    """

    def step(self, first_step, y, y_eval, f_info, f_eval_info, state):
        step_size, accept, result, new_state = super().step(first_step, y, y_eval, f_info, f_eval_info, state)
        loss, loss_eval = f_info.as_min(), f_eval_info.as_min()
        tie = jnp.abs(loss_eval - loss) <= ROUNDING_EPS * jnp.finfo(jnp.result_type(loss)).eps * jnp.abs(loss)
        step_size = jnp.where(tie & ~accept, state.step_size, step_size)
        return step_size, accept | tie, result, eqx.tree_at(lambda s: s.step_size, new_state, step_size)


@partial(jax.jit, static_argnums=(0, 3, 4, 5))
def solve_batch(residuals: Callable, starts, args, rtol: float, atol: float, max_steps: int):
    """Solve ``min ||residuals(u, args)||²`` from each row of ``starts`` (vmapped).

    Returns (solutions, result indices, step counts, costs Σ r²).
    """
    solver = levenberg_marquardt(rtol, atol)

    def one(start):
        solution = optx.least_squares(residuals, solver, start, args=args, max_steps=max_steps, throw=False)
        r = residuals(solution.value, args)
        return solution.value, result_index(solution.result), solution.stats["num_steps"], jnp.sum(r * r)

    if starts.shape[0] == 1:  # a batch of one: skip vmap's batched linear algebra
        return jax.tree_util.tree_map(lambda a: jnp.asarray(a)[None], one(starts[0]))
    return jax.vmap(one)(starts)


@partial(jax.jit, static_argnums=0)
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


@dataclass(frozen=True, eq=False)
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
    x0,
    args=None,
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
        np.asarray(x),
        np.sqrt(np.diag(covariance)),
        covariance,
        chi2,
        dof,
        int(steps[0]),
        status_name(index),
        status_message(index),
    )
    if throw and not result.converged:
        raise ConvergenceError(f"least squares did not converge: {result.status}: {result.message}", result)
    return result
