"""The report folder of a model comparison by PSIS-LOO (``brdffit posterior FILE --model a,b``).

``report.html`` ranks the models (elpd, Δelpd ± dse, stacking weights, Pareto k,
AIC and BIC beside them) with two figures; ``summary.json`` holds the ranking
and every model's posterior summary; each model's own posterior report is in
a subfolder named after it.
"""

from __future__ import annotations

import html
import warnings
from pathlib import Path
from urllib.parse import quote

import numpy as np

from .._atomic import atomic_folder
from ..data import Measurements
from .json import write_json
from .posterior_report import _png, write_posterior_report


def evidence_summary(evidence) -> dict:
    """summary.json: the ranking and each model's posterior summary."""
    return {
        "evidence": evidence.to_dict(),
        "models": {name: post.to_dict() for name, post in evidence.posteriors.items()},
    }


def _figures(evidence) -> dict[str, bytes]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = evidence.rows
    figures = {}
    # as arviz.plot_compare: each model's elpd ± se, and below it the difference to the best ± dse
    fig, ax = plt.subplots(figsize=(7.0, 0.6 * len(rows) + 1.4))
    y = np.arange(len(rows))[::-1].astype(float)
    ax.errorbar(
        [r["elpd_loo"] for r in rows],
        y,
        xerr=[r["se"] for r in rows],
        fmt="o",
        mfc="white",
        color="k",
        label="elpd ± se",
    )
    best = rows[0]["elpd_loo"]
    if len(rows) > 1:
        ax.errorbar(
            [best - r["elpd_diff"] for r in rows[1:]],
            y[1:] - 0.25,
            xerr=[r["dse"] for r in rows[1:]],
            fmt="^",
            color="tab:gray",
            label="best − Δelpd ± dse",
        )
    ax.axvline(best, color="tab:gray", lw=0.8, ls="--")
    ax.set_yticks(y, [r["model"] for r in rows])
    ax.set_xlabel("elpd_loo (log density; higher predicts left-out data better)")
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    figures["compare.png"] = _png(fig)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7.0, 3.2))
    for row in rows:
        k = np.asarray(evidence.loo[row["model"]].pareto_k)
        ax.plot(np.arange(k.size), k, ".", ms=3, label=row["model"])
    ax.axhline(rows[0]["k_threshold"], color="tab:red", lw=0.8, ls="--", label="threshold")
    ax.set_xlabel("observation (measured configuration)")
    ax.set_ylabel("Pareto k")
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    figures["pareto_k.png"] = _png(fig)
    plt.close(fig)
    return figures


def _html(evidence, figures, measurements: Measurements) -> str:
    import base64

    from .show import summarize

    rows = []
    for rank, row in enumerate(evidence.rows, 1):
        link = f'<a href="{quote(row["model"])}/report.html">{html.escape(row["model"])}</a>'
        rows.append((rank, link, row))
    header = ("rank", "model", "elpd_loo ± se", "p_loo", "Δelpd ± dse", "weight", "max Pareto k", "AIC", "BIC", "chain")
    body = "".join(
        "<tr>"
        + "".join(
            f"<td>{cell}</td>"
            for cell in (
                rank,
                link,
                f"{row['elpd_loo']:.2f} ± {row['se']:.2f}",
                f"{row['p_loo']:.2f}",
                "—" if rank == 1 else f"{row['elpd_diff']:.2f} ± {row['dse']:.2f}",
                f"{row['weight']:.3f}",
                f"{row['pareto_k_max']:.2f}" + (f" ({row['bad_k']} above)" if row["bad_k"] else ""),
                f"{row['aic']:.6g}",
                f"{row['bic']:.6g}",
                "converged" if row["converged"] else '<span class="bad">NOT converged</span>',
            )
        )
        + "</tr>"
        for rank, link, row in rows
    )
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    image = {name: base64.b64encode(data).decode("ascii") for name, data in figures.items()}
    notes = "".join(f"<li>{html.escape(note)}</li>" for note in evidence.warnings()) or "<li>none</li>"
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>brdffit model evidence</title>
<style>body{{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}}
table{{border-collapse:collapse;margin:1em 0}}td,th{{border:1px solid #ccc;padding:3px 8px;font-size:90%}}
th{{background:#eee}}.bad{{color:#b00;font-weight:bold}}img{{max-width:100%}}
pre{{background:#f6f6f6;padding:1em;overflow-x:auto}}</style></head><body>
<h1>Which model the data support</h1>
<p><b>{html.escape(evidence.verdict())}</b></p>
<h2>Data</h2><pre>{html.escape(summarize(measurements))}</pre>
<h2>Ranking by PSIS-LOO</h2>
<p>elpd_loo is the expected log predictive density of a left-out measurement, summed over the
{evidence.observations} measured configurations (Vehtari, Gelman &amp; Gabry 2017). Δelpd is the difference to the best
model, with the standard error of that difference (dse): more than 4 dse is a clear preference, less than 2 none.
Weights are stacking weights (Yao et al. 2018). A Pareto k above {evidence.rows[0]["k_threshold"]:.2f} marks a
measurement whose leave-one-out estimate is unreliable. AIC and BIC are those of each model's
Levenberg–Marquardt fit, for comparison. Each model's name links to its posterior report.</p>
<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>
<h3>Warnings</h3><ul>{notes}</ul>
<figure><img alt="elpd of each model" src="data:image/png;base64,{image["compare.png"]}">
<figcaption>elpd ± se of each model; triangles: the best model's elpd minus the difference, ± dse</figcaption></figure>
<figure><img alt="Pareto k" src="data:image/png;base64,{image["pareto_k.png"]}">
<figcaption>Pareto k of every measurement, per model</figcaption></figure>
<h2>Text report</h2><pre>{html.escape(evidence.table())}</pre>
<p>Files: summary.json, compare.png, pareto_k.png, and a posterior report folder per model. Made by brdffit.</p>
</body></html>
"""


def write_evidence_report(evidence, measurements: Measurements, out, *, force: bool = False) -> Path:
    """Write the comparison's report folder ``out`` atomically, with each model's posterior report inside."""
    with atomic_folder(out, overwrite=force) as staging:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            figures = _figures(evidence)
        for name, data in figures.items():
            (staging / name).write_bytes(data)
        for name, post in evidence.posteriors.items():
            write_posterior_report(post, measurements, staging / name)
        write_json(evidence_summary(evidence), staging / "summary.json")
        (staging / "report.html").write_text(_html(evidence, figures, measurements), encoding="utf-8")
    return Path(out)
