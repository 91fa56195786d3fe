"""optimistix's Levenberg–Marquardt as brdffit configures it: a normal-equation linear solve and a trust region
that accepts rounding-level steps.

Imported when a solve is first traced (``_solver.solve_batch``,
``brdffit/batch/_solve.py``), not when brdffit is imported.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.flatten_util
import jax.numpy as jnp
import jax.scipy as jsp
import lineax as lx
import optimistix as optx

from .._compat import trust_region_step_size, with_trust_region_step_size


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
        step_size = jnp.where(tie & ~accept, trust_region_step_size(state), step_size)
        return step_size, accept | tie, result, with_trust_region_step_size(new_state, step_size)
