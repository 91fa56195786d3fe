"""brdffit: microfacet and specular-lobe parameters from gonioreflectometer data.

The public API is flat: ``brdffit.read_csv``, ``brdffit.evaluate``,
``brdffit.models.get`` …  Computations run in float64 inside
``jax.enable_x64`` without changing the caller's global JAX configuration
(see :mod:`brdffit._numerics`).
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("brdffit")
except PackageNotFoundError:  # running from a source tree
    __version__ = "0.0.0+unknown"

from . import conventions, geometry, models, report
from .data import Measurements
from .evaluate import (
    brdf_cos_to_brdf,
    brdf_to_brdf_cos,
    brdf_to_reflectance_factor,
    directional_albedo,
    evaluate,
    reflectance_factor_to_brdf,
)
from .io import MeasurementFileError, read_csv, read_instrument, write_csv
from .models import seed

__all__ = [
    "__version__", "conventions", "geometry", "models", "report", "seed", "Measurements",
    "evaluate", "directional_albedo",
    "brdf_to_brdf_cos", "brdf_cos_to_brdf", "brdf_to_reflectance_factor", "reflectance_factor_to_brdf",
    "MeasurementFileError", "read_csv", "read_instrument", "write_csv",
]

from .fit import Comparison, FitError, FitResult, compare, fit  # noqa: E402
from .residuals import LOSSES  # noqa: E402
from .solver import ConvergenceError, LeastSquaresResult, least_squares  # noqa: E402

from .batch import BatchResult, Problems, fit_batch, problems_from_arrays, problems_from_measurements  # noqa: E402
from .posterior import Posterior, posterior  # noqa: E402
from .priors import Prior  # noqa: E402
from .devices import use_cpu_cores  # noqa: E402

__all__ += ["Comparison", "FitError", "FitResult", "compare", "fit", "LOSSES", "ConvergenceError",
            "LeastSquaresResult", "least_squares", "Posterior", "posterior", "Prior",
            "BatchResult", "Problems", "fit_batch", "problems_from_arrays", "problems_from_measurements",
            "use_cpu_cores"]
