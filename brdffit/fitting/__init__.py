"""Fitting one model to one set of measurements: Levenberg–Marquardt with honest standard errors.

The stage between a model and a posterior.  Modules:

* ``_layout.py``: how a vector of unbounded coordinates maps to model parameters;
* ``_starts.py``: starting points read from the data, the multistart grid;
* ``_residuals.py``: the residual forms (``LOSSES``), masks and fit metrics;
* ``_solver.py``: the batched solve and the generic ``least_squares``; ``_lm.py``: optimistix's
  Levenberg–Marquardt as brdffit configures it (imported when a solve is first traced);
* ``_checks.py``: checks of a fit's inputs;
* ``_single.py``: one model fitted (``fit_model``); ``_fit.py``: ``fit``, one model or several;
* ``_result.py``: ``FitResult`` and its report;
* ``_comparison.py``: ``compare`` and ``Comparison``.
"""

from ._comparison import Comparison, compare
from ._fit import fit
from ._layout import Layout
from ._residuals import LOSS_HELP, LOSSES
from ._result import FitError, FitResult
from ._solver import ConvergenceError, LeastSquaresResult, least_squares


def __getattr__(name: str):
    if name == "NormalCholesky":  # lineax's solver class: imported with the solver, on first use
        from ._lm import NormalCholesky

        return NormalCholesky
    raise AttributeError(f"module 'brdffit.fitting' has no attribute {name!r}")


__all__ = [
    "Comparison",
    "compare",
    "Layout",
    "LOSS_HELP",
    "LOSSES",
    "FitError",
    "FitResult",
    "fit",
    "ConvergenceError",
    "LeastSquaresResult",
    "NormalCholesky",  # pyright: ignore[reportUnsupportedDunderAll]  # __getattr__ gives it
    "least_squares",
]
