"""brdffit: microfacet and specular-lobe parameters from gonioreflectometer data.

The public API is flat: ``brdffit.read_csv``, ``brdffit.fit``,
``brdffit.posterior``, ``brdffit.models.get`` …  The pipeline's stages are
packages of small private modules (file → ``Measurements`` →
``brdffit.models`` → ``brdffit.fitting`` → ``brdffit.sampling`` /
``brdffit.batch`` → ``brdffit.svbrdf``, ``brdffit.export``,
``brdffit.report``).  Computations run in float64 inside
``jax.enable_x64`` without changing the caller's global JAX configuration
(see ``brdffit/_numerics.py``).
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("brdffit")
except PackageNotFoundError:  # running from a source tree
    __version__ = "0.0.0+unknown"

from . import conventions, geometry, models, report
from ._evaluate import (
    brdf_cos_to_brdf,
    brdf_to_brdf_cos,
    brdf_to_reflectance_factor,
    directional_albedo,
    evaluate,
    reflectance_factor_to_brdf,
)
from .batch import BatchResult, BatchStatus, Problems, fit_batch, problems_from_arrays, problems_from_measurements
from .data import Measurements
from .devices import use_cpu_cores
from .fitting import (
    LOSSES,
    Comparison,
    ConvergenceError,
    FitError,
    FitResult,
    LeastSquaresResult,
    compare,
    fit,
    least_squares,
)
from .io import MeasurementFileError, read_csv, read_instrument, write_csv
from .models import seed
from .sampling import Posterior, Prior, posterior

__all__ = [
    "__version__",
    "conventions",
    "geometry",
    "models",
    "report",
    "seed",
    "Measurements",
    "evaluate",
    "directional_albedo",
    "brdf_to_brdf_cos",
    "brdf_cos_to_brdf",
    "brdf_to_reflectance_factor",
    "reflectance_factor_to_brdf",
    "MeasurementFileError",
    "read_csv",
    "read_instrument",
    "write_csv",
    "Comparison",
    "FitError",
    "FitResult",
    "compare",
    "fit",
    "LOSSES",
    "ConvergenceError",
    "LeastSquaresResult",
    "least_squares",
    "Posterior",
    "posterior",
    "Prior",
    "BatchResult",
    "BatchStatus",
    "Problems",
    "fit_batch",
    "problems_from_arrays",
    "problems_from_measurements",
    "use_cpu_cores",
]
