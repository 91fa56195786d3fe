"""``fit()``, the public entry point: one model (``_single.py``) or several, ranked (``_comparison.py``)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from ..data import Measurements
from ..models import Model, names
from ._comparison import Comparison, compare
from ._result import FitResult
from ._single import fit_model
from ._solver import DEFAULT_ATOL, DEFAULT_RTOL


def fit(
    measurements: Measurements,
    model: Model | str | Sequence[str],
    *,
    init: Mapping[str, float] | None = None,
    fix: Mapping[str, float] | None = None,
    bounds: Mapping[str, Sequence[float]] | None = None,
    loss: str | None = None,
    multistart: int = 5,
    theta_max: float | None = None,
    retro_hole: float | None = None,
    options: Mapping[str, Any] | None = None,
    max_steps: int | None = None,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    throw: bool = True,
) -> FitResult | Comparison:
    """Fit ``model`` to ``measurements`` by Levenberg–Marquardt; return a ``FitResult``.

    ``model`` is a name (``"beckmann"``, ``"ggx+blinn_phong"``), a ``Model``,
    a list of names, or ``"all"`` (every registered single-lobe model); the
    last two return a ``Comparison``.

    - ``init``: starting values (added to the multistart set; others are read from the data).
    - ``fix``: parameters held at given values, e.g. ``{"f0": 0.04}``.
    - ``bounds``: narrower bounds, e.g. ``{"sigma": (0.05, 0.5)}``.
    - ``loss``: a residual form of ``brdffit.LOSSES`` (default chi2 with stderr, else log).
    - ``multistart``: number of roughness starts (factor-2 grid around the width read from the data).
    - ``theta_max`` / ``retro_hole``: masks in degrees; per-sample ``weight`` is always applied.
    - ``options``: model options (``masking="correlated"``, ``thread_phi``).
    - ``max_steps``: the solver's step limit (default 500, 2,000 for a mixture); at the limit,
      MINUIT's EDM test decides whether the fit has reached its minimum.
    - ``rtol`` / ``atol``: the solver's relative and absolute tolerances (optimistix's
      Levenberg–Marquardt; defaults ``DEFAULT_RTOL``, ``DEFAULT_ATOL``).
    - ``throw``: raise ``FitError`` when the solver does not converge (else inspect ``.converged``).
    """
    settings = dict(
        init=init,
        fix=fix,
        bounds=bounds,
        loss=loss,
        multistart=multistart,
        theta_max=theta_max,
        retro_hole=retro_hole,
        options=options,
        max_steps=max_steps,
        rtol=rtol,
        atol=atol,
    )
    if (isinstance(model, str) and model == "all") or isinstance(model, (list, tuple)):
        return compare(measurements, names() if isinstance(model, str) else model, **settings)  # pyright: ignore[reportArgumentType]  # fit's keywords
    return fit_model(measurements, model, throw=throw, **settings)  # pyright: ignore[reportArgumentType]  # fit's keywords; one model
