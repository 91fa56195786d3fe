"""Posterior roughness intervals of the MERL materials: the table in ``docs/real_materials/intervals.csv``.

For each material, its NBRDF stand-in (``brdffit.datasets.nbrdf``) is
measured over a stated design without added noise, and the posterior of
each model is sampled with ``brdffit.posterior``: the lognormal likelihood
with its scale ``ln_sigma`` sampled, so the scale measures how far the
model is from the material (as for the blue-acrylic report on the
real-materials page), default priors, 32 walkers, ``steps="auto"``.  Each
row gives one parameter of one model for one material: the posterior
median, the 68 % and 95 % central intervals, the LM value and standard
error, and the chain's τ, R̂, ESS and convergence.

What an interval means: the uncertainty of the parameter *given the NBRDF
stand-in, the design and the likelihood*, with the model's misfit taken as
lognormal scatter.  It is not the measurement error of the original MERL
scans, which the stand-in does not carry.

``run`` is resumable: rows already in the CSV are kept and their materials
skipped, and the CSV is rewritten atomically after every material.
``benchmarks/merl_intervals.py`` is its command line.
"""

from __future__ import annotations

import csv
import io
import math
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path

import numpy as np

MODELS: dict[str, tuple[str, ...]] = {"cook_torrance": ("sigma", "f0"), "ggx": ("alpha",)}
LABELS = {"cook_torrance": "Cook–Torrance + diffuse (RGB)", "ggx": "GGX + diffuse (RGB)"}
COLUMNS = (
    "material",
    "model",
    "parameter",
    "median",
    "q16",
    "q84",
    "q2.5",
    "q97.5",
    "lm_value",
    "lm_stderr",
    "misfit_scale",
    "tau_max",
    "rhat_max",
    "ess_min",
    "steps",
    "converged",
    "message",
    "seconds",
)


def material_rows(
    material: str,
    measurements,
    models: Mapping[str, Sequence[str]] = MODELS,
    *,
    steps: int | str = "auto",
    walkers: int | None = None,
    seed: int = 0,
) -> list[dict]:
    """The rows of one material: each model's posterior, one row per parameter of interest."""
    from ..sampling import posterior

    rows = []
    for model, parameters in models.items():
        started = time.perf_counter()
        result = posterior(measurements, model, steps=steps, walkers=walkers, seed=seed, progress=False)
        seconds = time.perf_counter() - started
        d = result.diagnostics
        finite = lambda values: [v for v in values if v is not None and math.isfinite(v)]  # noqa: E731
        tau = finite(d["autocorr_time"].values())
        ess = finite(d["ess"].values())
        summary = result.summary()
        for name in parameters:
            rows.append(
                {
                    "material": material,
                    "model": model,
                    "parameter": name,
                    **{k: summary[name][k] for k in ("median", "q16", "q84", "q2.5", "q97.5")},
                    "lm_value": float(result.fit.values[name]),
                    "lm_stderr": float(result.fit.stderr.get(name) or math.nan),
                    "misfit_scale": float(np.exp(np.median(result.sample("ln_sigma")))),
                    "tau_max": max(tau) if tau else math.nan,
                    "rhat_max": float(max(d["rhat"].values())),
                    "ess_min": min(ess) if ess else math.nan,
                    "steps": int(d["steps"]),
                    "converged": bool(d["converged"]),
                    "message": d["message"],
                    "seconds": seconds,
                }
            )
    return rows


def read_rows(path) -> list[dict]:
    """The rows of an intervals CSV (numbers as floats, ``converged`` as bool)."""
    rows = []
    with open(path, newline="", encoding="utf-8") as stream:
        for row in csv.DictReader(line for line in stream if not line.startswith("#")):
            for key in COLUMNS:
                if key in ("material", "model", "parameter", "message"):
                    continue
                row[key] = row[key] == "True" if key == "converged" else float(row[key])
            row["steps"] = int(row["steps"])
            rows.append(row)
    return rows


def write_rows(path, rows: Iterable[dict], header: str = "") -> Path:
    """The CSV (``COLUMNS``, six significant digits), written atomically; ``header``: ``#`` lines above it."""
    from .._atomic import atomic_write

    text = io.StringIO()
    for line in header.splitlines():
        text.write(f"# {line}\n")
    writer = csv.DictWriter(text, COLUMNS, lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: f"{v:.6g}" if isinstance(v, float) else v for k, v in row.items()})
    with atomic_write(Path(path), "w", overwrite=True) as stream:
        stream.write(text.getvalue())
    return Path(path)


def _material_job(job) -> tuple[str, list[dict]]:
    material, measure, models, settings = job
    return material, material_rows(material, measure(material), models, **settings)


def run(
    materials: Sequence[str],
    measure: Callable[[str], object],
    out,
    *,
    models: Mapping[str, Sequence[str]] = MODELS,
    steps: int | str = "auto",
    walkers: int | None = None,
    seed: int = 0,
    jobs: int = 1,
    header: str = "",
    say: Callable[[str], None] = print,
) -> list[dict]:
    """Rows for ``materials`` (``measure(name)`` gives each one's measurements), kept in the CSV ``out``.

    Rows of materials already in ``out`` (for every model asked) are kept and
    those materials skipped, so a stopped run continues where it stopped.
    ``jobs`` > 1 samples that many materials at once, each in a process of
    its own (``measure`` must then be a module-level function); the CSV keeps
    the order of ``materials``.
    """
    out = Path(out)
    rows = read_rows(out) if out.exists() else []
    done = {(r["material"], r["model"]) for r in rows}
    todo = [m for m in materials if not all((m, model) in done for model in models)]
    rows = [r for r in rows if r["material"] not in todo]
    order = {m: k for k, m in enumerate(materials)}
    settings = dict(steps=steps, walkers=walkers, seed=seed)
    jobs_list = [(m, measure, dict(models), settings) for m in todo]
    if jobs > 1 and len(todo) > 1:
        import multiprocessing

        pool = multiprocessing.get_context("spawn").Pool(min(jobs, len(todo)))
        finished = pool.imap_unordered(_material_job, jobs_list)
    else:
        pool, finished = None, map(_material_job, jobs_list)
    try:
        for count, (material, new) in enumerate(finished, start=1):
            rows = sorted(rows + new, key=lambda r: order.get(r["material"], len(order)))
            write_rows(out, rows, header)
            summary = ", ".join(
                f"{r['model']} {r['parameter']} {r['median']:.4g} [{r['q2.5']:.4g}, {r['q97.5']:.4g}]"
                f"{'' if r['converged'] else ' NOT CONVERGED'}"
                for r in new
            )
            seconds = sum({r["model"]: r["seconds"] for r in new}.values())
            say(f"{count:3d}/{len(todo)} {material}: {summary} ({seconds:.0f} s)")
    finally:
        if pool is not None:
            pool.terminate()
    return rows


def plot_forest(rows: Sequence[dict], path, parameters: Mapping[str, str] | None = None) -> Path:
    """A forest plot per model: materials sorted by the roughness median, 68 % (thick) and 95 % (thin) bars.

    Two panels per model, sharing the materials: the intervals on a log axis
    (where the roughness spans decades), and the same intervals divided by
    the median (where their widths can be compared).  Chains that did not
    converge are drawn in red.  ``parameters`` maps each model to the
    parameter drawn (default: its first parameter of interest).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import NullFormatter

    from .._atomic import atomic_write

    parameters = dict(parameters or {m: p[0] for m, p in MODELS.items()})
    models = [m for m in parameters if any(r["model"] == m for r in rows)]
    count = max(sum(r["model"] == m and r["parameter"] == parameters[m] for r in rows) for m in models)
    figure, axes = plt.subplots(
        1,
        2 * len(models),
        figsize=(4.2 * 2 * len(models), 1.4 + 0.13 * count),
        squeeze=False,
        gridspec_kw={"width_ratios": [3, 2] * len(models)},
    )
    for k, model in enumerate(models):
        absolute, relative = axes[0][2 * k], axes[0][2 * k + 1]
        chosen = sorted(
            (r for r in rows if r["model"] == model and r["parameter"] == parameters[model]), key=lambda r: r["median"]
        )
        y = np.arange(len(chosen))
        colour = ["C0" if r["converged"] else "C3" for r in chosen]
        for axis, scale in ((absolute, [1.0] * len(chosen)), (relative, [r["median"] for r in chosen])):
            low95, high95, low68, high68, middle = (
                np.array([r[key] for r in chosen]) / scale for key in ("q2.5", "q97.5", "q16", "q84", "median")
            )
            axis.hlines(y, low95, high95, colors=colour, linewidth=0.9)
            axis.hlines(y, low68, high68, colors=colour, linewidth=3.0)
            axis.scatter(middle, y, s=3, c="k", zorder=3)
            axis.set_ylim(-1, len(chosen))
            axis.grid(axis="x", which="both", alpha=0.3)
        absolute.set_yticks(y, [r["material"] for r in chosen], fontsize=5 if len(chosen) > 30 else 8)
        relative.set_yticks(y, [])
        absolute.set_xscale("log")
        absolute.xaxis.set_minor_formatter(NullFormatter())  # labelled minor ticks overlap over a decade
        absolute.set_xlabel(f"{parameters[model]}: median, 68 % and 95 % intervals")
        relative.set_xlabel("the same ÷ the median")
        flagged = sum(not r["converged"] for r in chosen)
        title = f"{LABELS.get(model, model)}: {len(chosen)} materials"
        absolute.set_title(title + (f", {flagged} not converged (red)" if flagged else ""), fontsize=9, loc="left")
    figure.tight_layout()
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=100)
    plt.close(figure)
    with atomic_write(Path(path), "wb", overwrite=True) as stream:
        stream.write(buffer.getvalue())
    return Path(path)


def _interval(row: dict) -> str:
    # "a [b]" would read as a Markdown reference link: the ranges are written lo–hi
    return f"{row['median']:.4g} · {row['q16']:.4g}–{row['q84']:.4g} · {row['q2.5']:.4g}–{row['q97.5']:.4g}"


def write_page(rows: Sequence[dict], path, *, design: str, command: str, total: int | None = None) -> Path:
    """The Markdown page of the table: what the intervals mean, a summary, the forest plot, every row.

    Generated from ``rows`` (the CSV), so its figures are the table's.  ``total``
    is the number of materials asked for, when the table is not yet complete.
    """
    from .._atomic import atomic_write

    materials = list(dict.fromkeys(r["material"] for r in rows))
    pairs = {(r["material"], r["model"]): r for r in rows}
    lines = [
        "<!-- GENERATED FILE: written by benchmarks/merl_intervals.py from intervals.csv; rerun it, do not edit. -->",
        "",
        "# MERL roughness with credible intervals",
        "",
        "The posterior roughness of every MERL material under two models, with 68 % and 95 % credible "
        "intervals: RGB Cook–Torrance + diffuse (σ, and its Fresnel f0) and RGB GGX + diffuse (α). The "
        "published tables (Ngan 2005, Löw 2012, Bagher 2012) give point estimates only.",
        "",
        "**What an interval means.** It is the uncertainty of the parameter *given* three things: the "
        "NBRDF stand-in of the material (a neural fit of the MERL scan, not the scan), the design below, "
        "and a lognormal likelihood whose scale is sampled. That scale, the misfit scale in the table, "
        "absorbs how far one lobe is from the material, so an interval is as wide as the model's misfit "
        "makes it. It is **not** the measurement error of the original MERL scans, which the stand-in "
        "does not carry, and another design (other angles, weights) can move the roughness itself by more "
        "than these intervals: compare the Cook–Torrance σ here with the Ngan-table fits on the "
        "[comparison page](comparison.md), made on a denser grid.",
        "",
        f"- **Design:** {design}",
        "- **Likelihood and priors:** lognormal, its scale `ln_sigma` sampled; brdffit's default priors; "
        "32 walkers; "
        '`steps="auto"` (blocks of 500 steps until the chain after burn-in is 75 τ long with R̂ ≤ 1.01, '
        "at most 30,000 steps).",
        f"- **Command:** `{command}` (resumable: rerun it to continue a stopped run). The rows are in "
        "[`intervals.csv`](intervals.csv).",
        "",
        "## Summary",
        "",
    ]
    count = len(materials)
    done = f"{count} materials" + (f" of {total} (the run is not finished)" if total and count < total else "")
    converged = sum(r["converged"] for r in pairs.values())
    lines.append(f"{done}; {len(pairs)} posteriors, {converged} converged (the others are flagged below).")
    lines.append("")
    heads = ("model", "parameter", "posteriors", "converged", "median τ", "max R̂", "median 95 % width ÷ median")
    lines.append("| " + " | ".join(heads + ("median misfit scale",)) + " |")
    lines.append("|---|---|---|---|---|---|---|---|")
    for model, parameters in MODELS.items():
        for name in parameters:
            chosen = [r for r in rows if r["model"] == model and r["parameter"] == name]
            if not chosen:
                continue
            width = np.median([(r["q97.5"] - r["q2.5"]) / r["median"] for r in chosen])
            lines.append(
                f"| {LABELS[model]} | {name} | {len(chosen)} | {sum(r['converged'] for r in chosen)} | "
                f"{np.median([r['tau_max'] for r in chosen]):.0f} | {max(r['rhat_max'] for r in chosen):.3f} | "
                f"{width:.3f} | {np.median([r['misfit_scale'] for r in chosen]):.2f} |"
            )
    lines += [
        "",
        "The misfit scale s = exp(median `ln_sigma`) is the likelihood's spread of ln f about the model: "
        "the model is typically off by a factor of about eˢ (s = 0.5: 1.65).",
        "",
        "![Posterior roughness of the MERL materials, sorted by the median, with 68 % (thick) and 95 % "
        "(thin) intervals](intervals.png)",
        "",
        "## Every material",
        "",
        "Each cell: the posterior median · its 68 % interval · its 95 % interval.",
        "",
        "| material | Cook–Torrance σ | Cook–Torrance f0 | GGX α | max τ | max R̂ | converged |",
        "|---|---|---|---|---|---|---|",
    ]
    for material in materials:
        cells = []
        for model, name in (("cook_torrance", "sigma"), ("cook_torrance", "f0"), ("ggx", "alpha")):
            row = next(
                (r for r in rows if (r["material"], r["model"], r["parameter"]) == (material, model, name)), None
            )
            cells.append(_interval(row) if row else "—")
        mine = [r for key, r in pairs.items() if key[0] == material]
        flags = ", ".join(f"{r['model']}: {'yes' if r['converged'] else 'no'}" for r in mine)
        lines.append(
            f"| {material} | {' | '.join(cells)} | {max(r['tau_max'] for r in mine):.0f} | "
            f"{max(r['rhat_max'] for r in mine):.3f} | {flags} |"
        )
    with atomic_write(Path(path), "w", overwrite=True) as stream:
        stream.write("\n".join(lines) + "\n")
    return Path(path)
