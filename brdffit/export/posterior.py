"""Exports of a posterior: the median material with the intervals of the renderer's own parameters, and draws.

``brdffit export POSTERIOR_DIR`` writes the material at the posterior median
(each parameter's), and puts in its metadata, under ``posterior``, the 68 %
and 95 % central intervals of every renderer value (``renderer_values``:
Mitsuba's alphas and reflectances, glTF's roughness and base colour,
MaterialX's a_k and α).  They come from posterior draws carried through the
export:

* where every conversion is exact (Beckmann, GGX and anisotropic GGX to
  Mitsuba: closed forms), each draw is converted as it is, so the intervals
  are the draws' own quantiles, exact under any monotone conversion;
* where the export refits a lobe (glTF, MaterialX, Mitsuba for other
  models: seconds a refit), the renderer values are linearised around the
  median, r(θ) ≈ r(θ̃) + J (θ − θ̃), with J from one refit per parameter a
  posterior standard deviation away (a secant across the posterior's width),
  and the draws are carried through that.  The metadata says which.

``--draws K`` writes K draws as material variants beside the median
(``material_draw01.xml`` …), each exported in full, with its parameters in
its metadata.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from ..sampling import StoredPosterior

INTERVAL_DRAWS = 200
_QUANTILES = {"q2.5": 2.5, "q16": 16.0, "median": 50.0, "q84": 84.0, "q97.5": 97.5}


def renderer_values(result) -> dict[str, float]:
    """An export's renderer parameters, flat: ``{"base_color[1]": 0.43, "roughness": 0.45, …}``."""
    flat: dict[str, float] = {}

    def visit(prefix: str, value) -> None:
        if isinstance(value, dict):
            for key, item in value.items():
                visit(f"{prefix}.{key}" if prefix else str(key), item)
        elif isinstance(value, (list, tuple, np.ndarray)):
            for index, item in enumerate(value):
                visit(f"{prefix}[{index}]", item)
        elif isinstance(value, (int, float, np.floating)) and not isinstance(value, bool):
            flat[prefix] = float(value)

    visit("", result.extra.get("renderer_values", {}))
    return flat


def material_of(stored: StoredPosterior, params: dict[str, float], name: str):
    from .common import FittedMaterial

    return FittedMaterial(stored.model, dict(params), name, str(stored.folder), stored.converged)


def _plan(stored, params, to, name, options):
    from ._export import plan

    return plan(material_of(stored, params, name), to, **options)


def renderer_intervals(
    stored: StoredPosterior, to: str, median_result, draws: int = INTERVAL_DRAWS, seed: int = 0, **options
) -> dict:
    """The ``posterior`` metadata of an export: intervals of every renderer value over ``draws`` draws."""
    chosen = stored.draws(draws, seed)
    centre = renderer_values(median_result)
    if median_result.exact:
        rows = [renderer_values(_plan(stored, params, to, "draw", options)) for params in chosen]
        method = f"{len(chosen)} posterior draws, each exported (every conversion exact)"
    else:
        median = stored.median()
        free = [n for n in stored.model.param_names if n in stored.names]
        spread = {n: float(np.std(stored.samples[:, stored.names.index(n)], ddof=1)) for n in free}
        jacobian = {}
        for name in free:
            step = spread[name] if spread[name] > 0 else 1e-6 * max(abs(median[name]), 1e-3)
            shifted = renderer_values(_plan(stored, {**median, name: median[name] + step}, to, "draw", options))
            jacobian[name] = {key: (shifted[key] - centre[key]) / step for key in centre}
        rows = [
            {key: centre[key] + sum(jacobian[n][key] * (params[n] - median[n]) for n in free) for key in centre}
            for params in chosen
        ]
        method = (
            f"linearised around the posterior median (the export refits): J from one refit per parameter one "
            f"posterior sd away, applied to {len(chosen)} posterior draws"
        )
    intervals = {}
    for key in centre:
        values = np.array([row[key] for row in rows])
        q = np.percentile(values, list(_QUANTILES.values()))
        intervals[key] = {label: float(v) for label, v in zip(_QUANTILES, q)}
        intervals[key]["exported"] = centre[key]
    out = {"folder": str(stored.folder), "point": "posterior median", "method": method, "intervals": intervals}
    if not median_result.exact:
        out["jacobian"] = jacobian  # ∂(renderer value)/∂(parameter) at the median: the export's sensitivities
    return out


def variant_paths(out, count: int) -> list[Path]:
    """``material.xml`` → ``material_draw01.xml`` … for ``count`` draws."""
    out = Path(out)
    width = max(2, len(str(count)))
    return [out.with_name(f"{out.stem}_draw{k:0{width}d}{out.suffix}") for k in range(1, count + 1)]


def export_posterior(
    folder,
    to: str,
    out,
    *,
    draws: int = 0,
    interval_draws: int = INTERVAL_DRAWS,
    seed: int = 0,
    name: str | None = None,
    overwrite: bool = False,
    progress=None,
    **options,
):
    """Write the median material to ``out`` with the intervals in its metadata, and ``draws`` variants beside it.

    Returns ``(median_result, [variant results])``.  Every output is checked
    before any is written; each is written atomically.
    """
    from ..sampling import read_posterior
    from ._export import with_validity, write
    from ._targets import check_output

    stored = read_posterior(folder)
    name = name or stored.model.name.replace("+", "_")
    paths = [check_output(to, out, overwrite)] + [check_output(to, p, overwrite) for p in variant_paths(out, draws)]
    say = progress or (lambda line: None)
    median_result = _plan(stored, stored.median(), to, name, options)
    say(f"renderer-value intervals from {interval_draws} posterior draws")
    posterior = renderer_intervals(stored, to, median_result, interval_draws, seed, **options)
    if stored.validity is not None:  # P(max albedo > 1) over the draws, as `brdffit posterior` measured it
        posterior["validity"] = stored.validity
    median_result = with_validity(
        dataclasses.replace(median_result, extra={**median_result.extra, "posterior": posterior})
    )
    variants = []
    for index, params in enumerate(stored.draws(draws, seed + 1) if draws else [], 1):
        say(f"draw {index}/{draws}")
        result = _plan(stored, params, to, f"{name}_draw{index:02d}", options)
        variants.append(
            dataclasses.replace(
                result, extra={**result.extra, "posterior_draw": {"folder": str(stored.folder), "index": index}}
            )
        )
    write(median_result, paths[0], overwrite=overwrite, protect=[])
    for result, path in zip(variants, paths[1:]):
        write(result, path, overwrite=overwrite, protect=[])
    return median_result, variants
