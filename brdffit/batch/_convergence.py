"""The single fit's convergence rule in a batch: MINUIT's EDM test of the problems stopped at their step limit.

``brdffit.fit`` calls a fit that stopped at its step limit converged when its estimated distance to
the minimum passes MINUIT's test (``brdffit/fitting/_convergence.py``); ``fit_batch`` applies the same
rule to each problem, from JᵀJ and Jᵀr in natural coordinates at its solution.
"""

from __future__ import annotations

import numpy as np

from ..fitting import ParameterLayout, edm_from_normal_equations, step_limit_indices, within_edm_tolerance
from ._problems import Problems
from ._result import NOT_CONVERGED
from ._solve import normal_equations_at


def stopped_at_step_limit(result: np.ndarray) -> np.ndarray:
    """(B,) bool: the solver's result codes (``optimistix.RESULTS`` indices) that are a stop at the step limit."""
    return np.isin(result, step_limit_indices())


def accept_by_edm(
    layout: ParameterLayout,
    problems: Problems,
    values: np.ndarray,
    cost: np.ndarray,
    status: np.ndarray,
    *,
    stopped: np.ndarray,
    sides: np.ndarray,
    accepted_as: int,
) -> int:
    """Give status ``accepted_as`` to the problems ``stopped`` at their step limit whose EDM passes (in place).

    ``stopped``: indices of problems that stopped at their step limit.  Tested are those of them
    still NOT_CONVERGED, with a finite cost, more values than free parameters and every coordinate
    inside its bounds (``sides``: one at a bound is held there instead, as before).  EDM is in units
    of the covariance's scale, χ²/dof unless the loss is chi2, as in ``brdffit.fit``.
    Returns how many were accepted.
    """
    inside = ~np.any(sides[stopped] != 0, axis=1)
    dof = problems.n_values[stopped] - layout.n_free
    tested = stopped[(status[stopped] == NOT_CONVERGED) & np.isfinite(cost[stopped]) & (dof > 0) & inside]
    if not tested.size or not layout.n_free:
        return 0
    gram, gradient = normal_equations_at(layout, values[tested], problems.take(tested), with_gradient=True)
    dof = problems.n_values[tested] - layout.n_free
    scale = cost[tested] / dof if problems.loss != "chi2" else np.ones(len(tested))
    accepted = tested[within_edm_tolerance(edm_from_normal_equations(gram, gradient, scale))]
    status[accepted] = accepted_as
    return len(accepted)
