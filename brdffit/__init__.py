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

import importlib
from typing import TYPE_CHECKING

# Names are imported on first use (PEP 562), so that ``import brdffit`` and
# the commands that need no JAX (``brdffit models``, ``show``, ``convert``,
# ``--help``) start without importing it: each name maps to the module that
# defines it.
_SUBMODULES = ("conventions", "geometry", "models", "report")
# stages reached as attributes too (``brdffit.datasets.load``), though not star-exported
_STAGES = ("batch", "datasets", "export", "fitting", "io", "sampling", "svbrdf")
_LOCATIONS = {
    "seed": ".models",
    "Measurements": ".data",
    "use_cpu_cores": ".devices",
    **dict.fromkeys(
        (
            "brdf_cos_to_brdf",
            "brdf_to_brdf_cos",
            "brdf_to_reflectance_factor",
            "directional_albedo",
            "evaluate",
            "reflectance_factor_to_brdf",
        ),
        "._evaluate",
    ),
    **dict.fromkeys(
        (
            "BatchResult",
            "BatchStatus",
            "Problems",
            "fit_batch",
            "problems_from_arrays",
            "problems_from_measurements",
        ),
        ".batch",
    ),
    **dict.fromkeys(
        (
            "LOSSES",
            "Comparison",
            "ConvergenceError",
            "FitError",
            "FitResult",
            "LeastSquaresResult",
            "compare",
            "fit",
            "least_squares",
        ),
        ".fitting",
    ),
    **dict.fromkeys(
        ("MeasurementFileError", "read_csv", "read_instrument", "read_measurements", "write_csv", "write_measurements"),
        ".io",
    ),
    **dict.fromkeys(("Evidence", "Posterior", "Prior", "compare_posteriors", "posterior"), ".sampling"),
}


if TYPE_CHECKING:  # the same names for type checkers and the API pages (static analysis)
    __version__: str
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
    from .io import (
        MeasurementFileError,
        read_csv,
        read_instrument,
        read_measurements,
        write_csv,
        write_measurements,
    )
    from .models import seed
    from .sampling import Evidence, Posterior, Prior, compare_posteriors, posterior


def __getattr__(name: str):
    if name == "__version__":
        from importlib.metadata import PackageNotFoundError, version

        try:
            value = version("brdffit")
        except PackageNotFoundError:  # running from a source tree
            value = "0.0.0+unknown"
    elif name in _SUBMODULES or name in _STAGES:
        value = importlib.import_module(f".{name}", __name__)
    elif name in _LOCATIONS:
        value = getattr(importlib.import_module(_LOCATIONS[name], __name__), name)
    else:
        raise AttributeError(f"module 'brdffit' has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))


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
    "read_measurements",
    "write_csv",
    "write_measurements",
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
    "Evidence",
    "compare_posteriors",
    "BatchResult",
    "BatchStatus",
    "Problems",
    "fit_batch",
    "problems_from_arrays",
    "problems_from_measurements",
    "use_cpu_cores",
]
