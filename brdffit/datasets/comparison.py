"""brdffit's fits of the MERL materials' NBRDF stand-ins beside the fits published for the measured MERL data.

What this compares, first: brdffit fits the NBRDF networks (neural stand-ins
of the MERL materials, ``brdffit.datasets.nbrdf``) sampled on a design,
while the published fits (Ngan 2005, Löw 2012) were made by their authors to
the measured MERL data.  Both are then scored on the NBRDF samples, which
favours brdffit: it was fitted to exactly those values.

``benchmarks/compare_published.py`` is the command line over ``run``:

    python benchmarks/compare_published.py [--out DIR] [--tables ngan|low|all|T1,T2] [--materials N]
                                           [--design merl|spherical] [--sizes A,B,C]

For every MERL material with a published fit in the chosen tables:

1. the material's NBRDF (brdffit.datasets) is sampled on a fixed design with
   θi or θo > 80° (and pairs below the horizon) excluded:
   * ``merl`` (default): MERL's own kind of grid, the data Ngan et al. fitted:
     θh = 90°·((i + ½)/nh)² (MERL's square-root spacing), θd = (j + ½)·90°/nd,
     φd = (k + ½)·180°/nφ, default 32 × 16 × 16 (5,102 samples kept), each
     pair rotated to its own half-vector azimuth φh = 2π·frac(k·0.618…)
     (isotropic materials do not care; anisotropic Ward's αy needs it);
   * ``spherical``: bbm's ``spherical_linearizer`` grid, uniform in θ and φ
     for ωi and ωo (the quadrature the metrics' sin θ weights assume),
     default 8 θi × 32 θo × 20 φo (5,120).  It cannot resolve highlights
     narrower than its 2.5° θo step, so fitted roughness then follows the grid;
2. brdffit fits each table's model (+ Lambertian diffuse, RGB, one shared
   shape) with the paper's metric as its loss, all materials as one batch
   (``fit_batch``), from a grid of 10 starts over the
   Beckmann-equivalent σ = 0.002 … 1 (``SECOND_START`` adds a start at small
   roughness; the lower cost wins); Blinn–Phong's n is bounded to [1, 1e6];
3. the published parameters are evaluated (as bbm defines the model, see
   brdffit.datasets.published) on the same samples with the same metric;
4. a CSV and a Markdown table (material, model, brdffit error, published
   error, ratio, brdffit roughness ± stderr, published roughness) and a PNG of
   the ratios are written to DIR, and the summary is printed: the median
   ratio, the share of pairs where brdffit ≤ published, Spearman's ρ between
   fitted and published roughness per model, and the wall time.  Each table
   is also ranked against its paper's Cook–Torrance table, by brdffit's and
   by the published roughness: how far the paper's own tables agree bounds
   the agreement to expect;
5. context, not a target: the richer published models of Bagher 2012 (shifted
   gamma, ``bagher_sgd.fit`` as bbm defines it) and Löw 2012 (ABC,
   ``abc_merl_params.csv`` as dj_brdf defines it) are evaluated (numpy, no
   fitting) on the same samples, with each loss the run used, next to
   brdffit's best error per material over that loss's tables:
   ``context.csv`` and ``context.md``, and one printed line per loss.

Ward in brdffit is anisotropic (αx, αy): its roughness is reported as
√(αx αy), with the ratio αx/αy in the CSV; the published Ward is isotropic.
"""

from __future__ import annotations

import argparse
import csv
import math
import time
from pathlib import Path

import numpy as np

from .._angles import unit_vectors
from .._evaluate import evaluate
from .._format import value_with_error
from ..batch import STATUS, BatchResult, Problems, fit_batch, problems_from_arrays
from ..devices import use_cpu_cores
from . import nbrdf, published

# table -> (brdffit model, loss, fitted roughness parameter, label)
TABLES = {
    "ngan_cooktorrance": ("cook_torrance", "ngan", "sigma", "Cook–Torrance (Ngan 2005)"),
    "ngan_ward": ("ward", "ngan", "alpha", "Ward (Ngan 2005)"),
    "ngan_blinnphong": ("blinn_phong", "ngan", "n", "Blinn–Phong (Ngan 2005)"),
    "low_cooktorrance_E1": ("cook_torrance", "low_e1", "sigma", "Cook–Torrance (Löw 2012, E1)"),
    "low_cooktorrance_E2": ("cook_torrance", "low_e2", "sigma", "Cook–Torrance (Löw 2012, E2)"),
}
GROUPS = {
    "ngan": [t for t in TABLES if t.startswith("ngan")],
    "low": [t for t in TABLES if t.startswith("low")],
    "all": list(TABLES),
}
GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0
GRID, ROUGHNESS = 10, (0.002, 1.0)  # fit_batch's start grid: 10 roughness values from 0.002 to 1
SECOND_START = False  # also start every fit from σ = 0.01 and keep the better (not needed with ROUGHNESS)
# Blinn–Phong's n is bounded to [1, 1e6] here (its model range is [0, 1e6]): fit_batch then maps it through
# a log-logit, log-like over the whole range, rather than a logit that is log-like only near 0.  The fits
# are the same (n ≥ 9 for every Ngan material).  (This first worked around fit_batch reading every n < 123
# on the logit as at its bound; that is fixed in fit_batch's bound test.)
BOUNDS = {"blinn_phong": {"n": (1.0, 1e6)}}
# context: published fits of richer models, evaluated only (name -> (source, label))
CONTEXT = {"sgd": ("bagher_sgd", "SGD (Bagher 2012)"), "abc": ("abc_merl_params", "ABC (Löw 2012)")}


def spherical_design(n_theta_i=8, n_theta_o=32, n_phi_o=20, theta_max=80.0):
    """(wi, wo) (n, 3): bbm's ``spherical_linearizer`` grid, the quadrature the metrics' sin θ weights assume.

    θi = (k + ½)·θmax/nθi at φi = 0, θo = (k + ½)·θmax/nθo, φo = k·360°/nφo
    (isotropy makes the φi axis redundant: only φo − φi matters, and the
    half vector still visits every azimuth, which anisotropic Ward's αy needs).
    """
    theta_i = np.deg2rad((np.arange(n_theta_i) + 0.5) * theta_max / n_theta_i)
    theta_o = np.deg2rad((np.arange(n_theta_o) + 0.5) * theta_max / n_theta_o)
    phi_o = 2.0 * np.pi * np.arange(n_phi_o) / n_phi_o
    ti, to, po = (a.ravel() for a in np.meshgrid(theta_i, theta_o, phi_o, indexing="ij"))
    wi = np.stack([np.sin(ti), np.zeros_like(ti), np.cos(ti)], axis=-1)
    wo = unit_vectors(to, po)
    return wi, wo


def merl_design(n_theta_h=32, n_theta_d=16, n_phi_d=16, theta_max=80.0):
    """(wi, wo) unit vectors (n, 3): a MERL-like (θh, θd, φd) grid (see the module docstring)."""
    theta_h = 0.5 * np.pi * ((np.arange(n_theta_h) + 0.5) / n_theta_h) ** 2
    theta_d = 0.5 * np.pi * (np.arange(n_theta_d) + 0.5) / n_theta_d
    phi_d = np.pi * (np.arange(n_phi_d) + 0.5) / n_phi_d
    th, td, pd = (a.ravel() for a in np.meshgrid(theta_h, theta_d, phi_d, indexing="ij"))
    d = unit_vectors(td, pd)
    wi = np.stack(
        [np.cos(th) * d[:, 0] + np.sin(th) * d[:, 2], d[:, 1], -np.sin(th) * d[:, 0] + np.cos(th) * d[:, 2]], axis=-1
    )
    h = np.stack([np.sin(th), np.zeros_like(th), np.cos(th)], axis=-1)
    wo = 2.0 * np.sum(wi * h, axis=-1, keepdims=True) * h - wi
    phi_h = 2.0 * np.pi * np.mod(np.arange(len(th)) * GOLDEN, 1.0)
    c, s = np.cos(phi_h)[:, None], np.sin(phi_h)[:, None]
    rotate = lambda w: np.concatenate([c * w[:, :1] - s * w[:, 1:2], s * w[:, :1] + c * w[:, 1:2], w[:, 2:]], 1)
    wi, wo = rotate(wi), rotate(wo)
    cos_max = math.cos(math.radians(theta_max))
    keep = (wi[:, 2] >= cos_max) & (wo[:, 2] >= cos_max) & (wi[:, 2] > 1e-9) & (wo[:, 2] > 1e-9)
    return wi[keep], wo[keep]


def metric(problems: Problems, prediction: np.ndarray) -> np.ndarray:
    """Σ r² of ``prediction`` (B, N, C) under the problems' residual form (the fit's own cost)."""
    y, factor, offset, slope = problems.y, problems.factor, problems.offset, problems.slope
    if problems.logarithmic:
        difference = np.log(offset + slope * np.clip(prediction, 0, None)) - np.log(
            offset + slope * np.clip(y, 0, None)
        )
    else:
        difference = prediction - y
    return np.sum((factor * difference) ** 2, axis=(1, 2))


def small_roughness_starts(model, problems, first: BatchResult):
    """A second start per problem: the first fit's albedos with a smooth lobe (σ = 0.01-equivalent)."""
    starts = first.values.copy()
    names = list(first.names)
    shape = {
        "cook_torrance": {"sigma": 0.01, "f0": 0.1},
        "ward": {"alpha_x": 0.012, "alpha_y": 0.012},
        "blinn_phong": {"n": 2.0 / 0.01**2},
    }[model]
    for key, value in shape.items():
        starts[:, names.index(key)] = value
    for c in "rgb":
        starts[:, names.index(f"kd_{c}")] = np.clip(starts[:, names.index(f"kd_{c}")], 1e-3, 0.9)
        starts[:, names.index(f"ks_{c}")] = np.clip(starts[:, names.index(f"ks_{c}")], 1e-3, None)
    return starts


def fitted_roughness(model, result: BatchResult):
    if model == "ward":
        ax, ay = result["alpha_x"], result["alpha_y"]
        value = np.sqrt(ax * ay)
        # delta method, ignoring the αx–αy correlation (reported separately as the ratio)
        error = 0.5 * value * np.hypot(result.error("alpha_x") / ax, result.error("alpha_y") / ay)
        return value, error, ax / ay
    key = {"cook_torrance": "sigma", "blinn_phong": "n"}[model]
    return result[key], result.error(key), np.full(len(result), np.nan)


def spearman(a, b) -> float:
    from scipy.stats import spearmanr

    ok = np.isfinite(a) & np.isfinite(b)
    return float(spearmanr(a[ok], b[ok]).statistic) if ok.sum() > 2 else math.nan  # pyright: ignore[reportAttributeAccessIssue]  # scipy-stubs


def run(tables, n_materials=None, design=("merl", (32, 16, 16)), out: Path | None = None, say=print, only=None):
    kind, sizes = design
    wi, wo = (spherical_design if kind == "spherical" else merl_design)(*sizes)
    say(f"design: {len(wi)} samples ({kind} grid {'×'.join(map(str, sizes))}, θ ≤ 80°)")
    rows, timing = [], {}
    started = time.perf_counter()
    cache: dict[str, np.ndarray] = {}
    context_errors: dict[str, dict[str, np.ndarray]] = {}
    context_by_loss: dict[tuple, dict[str, np.ndarray]] = {}
    for table in tables:
        model, loss, _, label = TABLES[table]
        fits = [f for f in published.read_table(table) if only is None or f.material in only][:n_materials]
        values = np.stack([cache.setdefault(f.material, nbrdf.load("merl/" + f.material).brdf(wi, wo)) for f in fits])
        problems = problems_from_arrays(wi, wo, values, loss=loss)
        t0 = time.perf_counter()
        # measured highlights are far sharper than the texel default grid (σ ≥ 0.02) assumes
        bounds = BOUNDS.get(model)
        first = fit_batch(problems, model, bounds=bounds, grid=GRID, roughness=ROUGHNESS)
        if SECOND_START:
            second = fit_batch(problems, model, bounds=bounds, starts=small_roughness_starts(model, problems, first))
            take_second = second.chi2 < first.chi2
        else:
            second, take_second = first, np.zeros(len(first), bool)
        timing[table] = time.perf_counter() - t0
        pick = lambda a, b, t=take_second: np.where(t.reshape((-1,) + (1,) * (a.ndim - 1)), b, a)
        result = BatchResult(
            model=first.model,
            loss=first.loss,
            names=first.names,
            values=pick(first.values, second.values),
            stderr=pick(first.stderr, second.stderr),
            status=pick(first.status, second.status),
            steps=first.steps + second.steps,
            chi2=pick(first.chi2, second.chi2),
            dof=first.dof,
            starts=first.starts,
            statistics=first.statistics,
        )
        ours = metric(
            problems,
            np.stack(
                [
                    np.asarray(evaluate(result.model, result.params(b), *_angles(wi, wo))).reshape(len(wi), 3)
                    for b in range(len(fits))
                ]
            ),
        )
        theirs = metric(problems, np.stack([published.evaluate(f, wi, wo) for f in fits]))
        key = (loss, tuple(f.material for f in fits))  # the same for every table of one loss: evaluate once
        if key not in context_by_loss:
            context_by_loss[key] = context_errors_for(problems, list(key[1]), wi, wo)
        context_errors[table] = context_by_loss[key]
        rough, rough_err, anisotropy = fitted_roughness(model, result)
        for b, f in enumerate(fits):
            rows.append(
                {
                    "material": f.material,
                    "table": table,
                    "model": model,
                    "loss": loss,
                    "brdffit_error": ours[b],
                    "published_error": theirs[b],
                    "ratio": ours[b] / theirs[b],
                    "brdffit_roughness": rough[b],
                    "brdffit_roughness_stderr": rough_err[b],
                    "published_roughness": published.roughness(f),
                    "ward_alpha_ratio": anisotropy[b],
                    "status": STATUS[int(result.status[b])],
                    "second_start_won": bool(take_second[b]),
                    "fit_cost": float(result.chi2[b]),
                }
            )
        ratios = np.array([r["ratio"] for r in rows if r["table"] == table])
        say(
            f"{label:32s} {len(fits):3d} materials  fit {timing[table]:6.1f} s  median ratio {np.median(ratios):.3f}"
            f"  brdffit ≤ published {np.mean(ratios <= 1.0) * 100:5.1f} %  second start won {take_second.sum()}"
        )
    wall = time.perf_counter() - started
    summary = summarise(rows, tables, wall, timing)
    context = context_rows(rows, context_errors)
    summary["context"] = summarise_context(context)
    for line in context_lines(summary["context"]):
        say(line)
    if out is not None:
        write_outputs(rows, summary, tables, Path(out), design, len(wi))
        write_context(context, summary["context"], Path(out), design, len(wi))
    return rows, summary


def _angles(wi, wo):
    deg = lambda w: (np.rad2deg(np.arccos(np.clip(w[:, 2], -1, 1))), np.rad2deg(np.arctan2(w[:, 1], w[:, 0])))
    (ti, pi), (to, po) = deg(wi), deg(wo)
    return ti, pi, to, po


def beckmann_equivalent(model, roughness):
    """σ for Cook–Torrance, α for Ward, √(2/(n + 2)) for Blinn–Phong (Walter 2007): all grow with roughness."""
    roughness = np.asarray(roughness, float)
    return np.sqrt(2.0 / (roughness + 2.0)) if model == "blinn_phong" else roughness


def summarise(rows, tables, wall, timing):
    """The summary; ``spearman_vs_reference`` ranks against the same paper's first table (its Cook–Torrance).

    ``fitted`` is brdffit's roughness against the reference table's published
    one; ``published`` is this table's published roughness against it, that is,
    how far the paper's own tables agree with each other.
    """
    ratios = np.array([r["ratio"] for r in rows])
    per_table = {}

    def column(table, key):
        return {r["material"]: float(beckmann_equivalent(r["model"], r[key])) for r in rows if r["table"] == table}

    for table in tables:
        sel = [r for r in rows if r["table"] == table]
        fitted = np.array([r["brdffit_roughness"] for r in sel])
        pub = np.array([r["published_roughness"] for r in sel])
        t_ratios = np.array([r["ratio"] for r in sel])
        per_table[table] = {
            "n": len(sel),
            "median_ratio": float(np.median(t_ratios)),
            "share_at_least_as_good": float(np.mean(t_ratios <= 1.0)),
            "spearman_roughness": spearman(fitted, pub),
            "fit_seconds": timing[table],
        }
        reference = next(t for t in TABLES if t.split("_")[0] == table.split("_")[0])
        if reference != table and reference in tables:
            ref, fitted, pub = (
                column(reference, "published_roughness"),
                column(table, "brdffit_roughness"),
                column(table, "published_roughness"),
            )
            common = sorted(set(ref) & set(pub))
            ref, fitted, pub = (np.array([values[m] for m in common]) for values in (ref, fitted, pub))
            per_table[table]["spearman_vs_reference"] = {
                "reference": reference,
                "fitted": spearman(fitted, ref),
                "published": spearman(pub, ref),
            }
    return {
        "pairs": len(rows),
        "median_ratio": float(np.median(ratios)),
        "share_at_least_as_good": float(np.mean(ratios <= 1.0)),
        "wall_seconds": wall,
        "fit_seconds": float(sum(timing.values())),
        "tables": per_table,
    }


def write_outputs(rows, summary, tables, out: Path, design, n_samples):
    out.mkdir(parents=True, exist_ok=True)
    with (out / "comparison.csv").open("w", newline="", encoding="utf-8") as stream:
        writer = csv.DictWriter(stream, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    lines = [
        f"# brdffit vs published fits ({n_samples} samples per material; design {design}, θ ≤ 80°)",
        "",
        (
            f"Pairs: {summary['pairs']}; median error ratio (brdffit / published) {summary['median_ratio']:.3f}; "
            f"brdffit at least as good on {summary['share_at_least_as_good'] * 100:.1f} %; "
            f"wall time {summary['wall_seconds']:.1f} s (fits {summary['fit_seconds']:.1f} s)."
        ),
        "",
        "| table | n | median ratio | brdffit ≤ published | Spearman ρ (roughness) | fit time (s) |",
        "|---|---|---|---|---|---|",
    ]
    for table, s in summary["tables"].items():
        lines.append(
            f"| {table} | {s['n']} | {s['median_ratio']:.3f} | {s['share_at_least_as_good'] * 100:.1f} % | "
            f"{s['spearman_roughness']:.3f} | {s['fit_seconds']:.1f} |"
        )
    checks = {t: s["spearman_vs_reference"] for t, s in summary["tables"].items() if "spearman_vs_reference" in s}
    if checks:
        lines += [
            "",
            (
                "Roughness ranks against the same paper's Cook–Torrance table (Beckmann-equivalent "
                "σ = √(2/(n + 2)) for Blinn–Phong):"
            ),
            "",
            "| table | reference | ρ, brdffit vs reference | ρ, published vs reference |",
            "|---|---|---|---|",
        ]
        lines += [f"| {t} | {c['reference']} | {c['fitted']:.3f} | {c['published']:.3f} |" for t, c in checks.items()]
    lines += [
        "",
        (
            "| material | table | brdffit error | published error | ratio | brdffit roughness ± stderr | "
            "published roughness |"
        ),
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['material']} | {r['table']} | {r['brdffit_error']:.4g} | {r['published_error']:.4g} | "
            f"{r['ratio']:.3f} | {value_with_error(r['brdffit_roughness'], r['brdffit_roughness_stderr'])} | "
            f"{r['published_roughness']:.4g} |"
        )
    (out / "comparison.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 4.5))
    for table in tables:
        r = np.array([row["ratio"] for row in rows if row["table"] == table])
        order = np.argsort(r)
        ax.semilogy(np.arange(len(r)) / max(len(r) - 1, 1), r[order], "o-", ms=3, label=TABLES[table][3])
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_xlabel("materials, sorted by ratio (fraction)")
    ax.set_ylabel("error ratio brdffit / published")
    ax.set_title("brdffit vs published fits on the MERL NBRDFs (below 1: brdffit better)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "ratios.png", dpi=120)
    plt.close(fig)


# -- context: the published SGD and ABC fits on the same samples ----------------------------------


def published_context(name):
    """{material: evaluator (wi, wo) -> (N, 3)} for a ``CONTEXT`` model, as its source defines it."""
    source = CONTEXT[name][0]
    if source in published.CSV_TABLES:
        return {
            m: (lambda wi, wo, row=row: published.evaluate_csv_row(source, row, wi, wo))
            for m, row in published.csv_rows_by_material(source).items()
        }
    return {
        m: (lambda wi, wo, fit=fit: published.evaluate(fit, wi, wo))
        for m, fit in published.fits_by_material(source).items()
    }


def context_errors_for(problems, materials, wi, wo):
    """{context model: (B,) error} under ``problems``' metric (``metric``); NaN where not tabulated."""
    errors = {}
    for name in CONTEXT:
        models = published_context(name)
        stack = np.stack([models[m](wi, wo) if m in models else np.zeros((len(wi), 3)) for m in materials])
        errors[name] = np.where([m in models for m in materials], metric(problems, stack), np.nan)
    return errors


def context_rows(rows, context_errors):
    """One row per (loss, material): brdffit's best error over that loss's tables, and the context errors."""
    best: dict[tuple[str, str], dict] = {}
    for table, errors in context_errors.items():
        sel = [r for r in rows if r["table"] == table]
        for b, r in enumerate(sel):
            key = (r["loss"], r["material"])
            if key not in best or r["brdffit_error"] < best[key]["brdffit_best_error"]:
                best[key] = {
                    "material": r["material"],
                    "loss": r["loss"],
                    "brdffit_best_table": table,
                    "brdffit_best_error": r["brdffit_error"],
                    **{f"{n}_error": float(errors[n][b]) for n in CONTEXT},
                }
    out = list(best.values())
    for r in out:
        for n in CONTEXT:
            r[f"ratio_brdffit_over_{n}"] = r["brdffit_best_error"] / r[f"{n}_error"]
    return out


def summarise_context(context):
    """Per loss: n, median errors, and the share of materials where brdffit's best ≤ each context model."""
    summary = {}
    for loss in dict.fromkeys(r["loss"] for r in context):
        sel = [r for r in context if r["loss"] == loss]
        s = {"n": len(sel), "brdffit_median_error": float(np.median([r["brdffit_best_error"] for r in sel]))}
        for n in CONTEXT:
            ratio = np.array([r[f"ratio_brdffit_over_{n}"] for r in sel])
            ok = np.isfinite(ratio)
            s[n] = {
                "n": int(ok.sum()),
                "median_error": float(np.nanmedian([r[f"{n}_error"] for r in sel])),
                "median_ratio": float(np.median(ratio[ok])) if ok.any() else math.nan,
                "share_brdffit_at_least_as_good": float(np.mean(ratio[ok] <= 1.0)) if ok.any() else math.nan,
            }
        summary[loss] = s
    return summary


def context_lines(summary):
    return [
        f"context ({loss}, {s['n']} materials): median error brdffit best {s['brdffit_median_error']:.4g}, "
        + ", ".join(
            f"{CONTEXT[n][1]} {s[n]['median_error']:.4g} (brdffit ≤ it on "
            f"{s[n]['share_brdffit_at_least_as_good'] * 100:.0f} %)"
            for n in CONTEXT
        )
        for loss, s in summary.items()
    ]


def write_context(context, summary, out: Path, design, n_samples):
    out.mkdir(parents=True, exist_ok=True)
    if not context:
        return
    with (out / "context.csv").open("w", newline="", encoding="utf-8") as stream:
        writer = csv.DictWriter(stream, fieldnames=list(context[0]))
        writer.writeheader()
        writer.writerows(context)
    sources = "; ".join(f"{label}: `{CONTEXT[n][0]}`" for n, (_, label) in CONTEXT.items())
    lines = [
        f"# Context: published SGD and ABC fits ({n_samples} samples per material; design {design}, θ ≤ 80°)",
        "",
        (
            "Different, richer models than brdffit's (context, not a target), evaluated as published "
            f"({sources}) on the same samples with the same metric; brdffit's error is its best over the "
            "run's tables with that loss."
        ),
        "",
        "| loss | n | brdffit best, median error | "
        + " | ".join(f"{CONTEXT[n][1]}: median error | brdffit ≤ it" for n in CONTEXT)
        + " |",
        "|---|---|---|" + "---|---|" * len(CONTEXT),
    ]
    for loss, s in summary.items():
        lines.append(
            f"| {loss} | {s['n']} | {s['brdffit_median_error']:.4g} | "
            + " | ".join(
                f"{s[n]['median_error']:.4g} | {s[n]['share_brdffit_at_least_as_good'] * 100:.1f} %" for n in CONTEXT
            )
            + " |"
        )
    lines += [
        "",
        "| material | loss | brdffit best (table) | brdffit error | "
        + " | ".join(f"{CONTEXT[n][1]} error | brdffit / it" for n in CONTEXT)
        + " |",
        "|---|---|---|---|" + "---|---|" * len(CONTEXT),
    ]
    for r in context:
        lines.append(
            f"| {r['material']} | {r['loss']} | {r['brdffit_best_table']} | {r['brdffit_best_error']:.4g} | "
            + " | ".join(f"{r[f'{n}_error']:.4g} | {r[f'ratio_brdffit_over_{n}']:.3f}" for n in CONTEXT)
            + " |"
        )
    (out / "context.md").write_text("\n".join(lines) + "\n", encoding="utf-8")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="compare_published.py", description=__doc__.splitlines()[0])  # pyright: ignore[reportOptionalMemberAccess]  # it has one
    parser.add_argument("--out", default="compare_published", help="output folder (default compare_published/)")
    parser.add_argument("--tables", default="ngan", help=f"ngan, low, all, or a comma list of {', '.join(TABLES)}")
    parser.add_argument("--materials", type=int, default=None, help="only the first N materials of each table")
    parser.add_argument("--only", default=None, help="only these materials (a comma list of MERL names)")
    parser.add_argument(
        "--design",
        default="merl",
        choices=["merl", "spherical"],
        help="merl: a MERL-like θh/θd/φd grid (default); spherical: bbm's θ/φ grid for ωi and ωo",
    )
    parser.add_argument(
        "--sizes",
        default=None,
        help="grid sizes: nθi,nθo,nφo (spherical, default 8,32,20) or nθh,nθd,nφd (merl, 32,16,16)",
    )
    parser.add_argument(
        "--devices",
        type=int,
        default=None,
        help="JAX CPU devices for fit_batch, as the CLI sets them (default: one per core)",
    )
    parser.add_argument(
        "--cache",
        action="store_true",
        help="use the CLI's persistent compilation cache ($BRDFFIT_CACHE_DIR or ~/.cache/brdffit/jax): "
        "a second run then skips most compilation",
    )
    args = parser.parse_args(argv)
    print(f"{use_cpu_cores(args.devices)} JAX CPU device(s)")
    if args.cache:
        from .._caches import enable_compilation_cache

        enable_compilation_cache()
    tables = GROUPS.get(args.tables) or [t.strip() for t in args.tables.split(",")]
    unknown = [t for t in tables if t not in TABLES]
    if unknown:
        parser.error(f"unknown table(s) {', '.join(unknown)}")
    only = None if args.only is None else {name.strip() for name in args.only.split(",") if name.strip()}
    if only is not None:
        known = {f.material for table in tables for f in published.read_table(table)}
        if not only or only - known:
            parser.error(
                f"--only: no published fit of {', '.join(sorted(only - known)) or 'any material'} in "
                f"{', '.join(tables)}"
            )
    sizes = args.sizes or ("8,32,20" if args.design == "spherical" else "32,16,16")
    design = (args.design, tuple(int(v) for v in sizes.split(",")))
    _, summary = run(tables, args.materials, design, Path(args.out), only=only)
    print(
        f"\n{summary['pairs']} material × model pairs: median ratio {summary['median_ratio']:.3f}, brdffit ≤ "
        f"published on {summary['share_at_least_as_good'] * 100:.1f} %"
    )
    for table, s in summary["tables"].items():
        check = s.get("spearman_vs_reference")
        against = (
            (
                f";  against {check['reference']}'s published roughness: brdffit {check['fitted']:.3f}, "
                f"published {check['published']:.3f}"
            )
            if check
            else ""
        )
        print(f"  {table:22s} Spearman ρ(roughness) = {s['spearman_roughness']:.3f}{against}")
    print(
        f"wall time {summary['wall_seconds']:.1f} s (fitting {summary['fit_seconds']:.1f} s); wrote {args.out}/"
        "comparison.csv, comparison.md, ratios.png, context.csv, context.md"
    )
    return 0
