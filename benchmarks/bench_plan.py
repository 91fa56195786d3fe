"""Adaptive acquisition (``brdffit plan``) against a uniform full-hemisphere grid, by simulation, in one run.

    python benchmarks/bench_plan.py [--batch 10] [--growth 0.25] [--pilot 30]

For three materials (a narrow Beckmann lobe, GGX over a diffuse base, an
anisotropic Ward lobe), ``data_synth`` measures with 2 % relative noise:

* **uniform**: every configuration of a full-hemisphere grid (θi 0–75° by 5°,
  θo 0–80° by 5°, φo by 15°, a 5° retro hole; for Ward the sample also turned
  to φi = 0, 45°, 90°), and random subsets of it; each fitted by
  ``brdffit.fit``, whose standard error of the roughness is the figure;
* **adaptive**: a pilot of ``--pilot`` random configurations of the same
  grid, then rounds of fit → ``plan_measurements`` (the larger of
  ``--batch`` configurations and ``--growth`` × those measured so far,
  Ds-optimal for the roughness, from the fit's Laplace approximation) →
  measure them → fit again, until the roughness's standard error is at most
  the full grid's.  The last round may overshoot: the count is where it
  ends, which favours the uniform grid.

The ratio is the full grid's size over the measurements the adaptive run
needed; the issue's target is ≥ 2 on every material.  Both curves (stderr
against measurements) are in the JSON and plotted to
``docs/images/plan_benchmark.png``.
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
from _results import ROOT, Run, compared, note  # noqa: E402

MATERIALS = {
    "narrow beckmann": ("beckmann", {"kd": 0.1, "ks": 0.5, "sigma": 0.05}, ("sigma",), (0.0, 0.0, 1.0)),
    "ggx + diffuse": ("ggx", {"kd": 0.3, "ks": 0.5, "alpha": 0.2}, ("alpha",), (0.0, 0.0, 1.0)),
    "anisotropic ward": (
        "ward",
        {"kd": 0.1, "ks": 0.5, "alpha_x": 0.1, "alpha_y": 0.3},
        ("alpha_x", "alpha_y"),
        (0.0, 90.0, 45.0),
    ),
}


def _measure(model, truth, angles, seed):
    import data_synth
    from data_synth.designs import Design

    design = Design(*angles)
    return data_synth.synthesize(model, truth, design, data_synth.Noise(relative=0.02), seed=seed)


def _stderr(measurements, model, interest):
    import brdffit

    fit = brdffit.fit(measurements, model, throw=False)
    return fit, np.array([fit.stderr[n] if fit.stderr.get(n) is not None else np.inf for n in interest])


def _concatenate(a, b):
    import brdffit

    return brdffit.Measurements(
        *(np.concatenate([getattr(a, k), getattr(b, k)]) for k in ("theta_i", "phi_i", "theta_o", "phi_o", "values")),
        stderr=np.concatenate([a.stderr, b.stderr]),
    )


def run_material(label, model, truth, interest, phi_i, batch, pilot, growth, seed=0):
    from brdffit.planning import Instrument, belief_from_fit, plan_measurements

    instrument = Instrument(
        theta_i=(0.0, 75.0, 5.0), theta_o=(0.0, 80.0, 5.0), phi_i=phi_i, phi_o=(0.0, 345.0, 15.0), retro_hole=5.0
    )
    grid = instrument.candidates()
    full = len(grid[0])
    rng = np.random.default_rng(seed)
    # uniform: the whole grid, and random subsets of it
    uniform = []
    for n in sorted({100, 200, 400, 800, 1600, full} & set(range(1, full + 1))):
        chosen = rng.choice(full, size=n, replace=False) if n < full else np.arange(full)
        data = _measure(model, truth, [g[chosen] for g in grid], seed + n)
        uniform.append((n, _stderr(data, model, interest)[1]))
    target = uniform[-1][1]
    print(f"{label}: uniform grid of {full}: stderr {dict(zip(interest, target))}", flush=True)

    # adaptive: a random pilot, then planned batches until every stderr is at most the full grid's
    chosen = rng.choice(full, size=pilot, replace=False)
    data = _measure(model, truth, [g[chosen] for g in grid], seed + 1)
    fit, stderr = _stderr(data, model, interest)
    adaptive = [(len(data), stderr)]
    round_ = 0
    while np.any(stderr > target) and len(data) < full:
        round_ += 1
        size = max(batch, int(growth * len(data)))  # a campaign grows in rounds: a fixed share more each time
        plan = plan_measurements(belief_from_fit(fit, seed=round_), instrument, size, interest)
        new = _measure(model, truth, (plan.theta_i, plan.phi_i, plan.theta_o, plan.phi_o), seed + 100 + round_)
        data = _concatenate(data, new)
        fit, stderr = _stderr(data, model, interest)
        adaptive.append((len(data), stderr))
        print(f"  {len(data)} measurements: stderr {dict(zip(interest, stderr.round(7)))}", flush=True)
    return {"full": full, "target": target, "uniform": uniform, "adaptive": adaptive, "interest": interest}


def _plot(results, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(1, len(results), figsize=(4.2 * len(results), 3.6))
    for ax, (label, result) in zip(np.atleast_1d(axes), results.items()):
        for k, name in enumerate(result["interest"]):
            n, s = zip(*[(n, v[k]) for n, v in result["uniform"]])
            ax.loglog(n, s, "o-", color=f"C{k}", label=f"{name}: uniform grid (subsets)")
            n, s = zip(*[(n, v[k]) for n, v in result["adaptive"]])
            ax.loglog(n, s, ".--", color=f"C{k}", label=f"{name}: adaptive (brdffit plan)")
        ax.set_title(label)
        ax.set_xlabel("measurements")
        ax.set_ylabel("stderr of the fit")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    figure.tight_layout()
    figure.savefig(path, dpi=90)
    plt.close(figure)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, default=10, help="configurations planned per round (default 10)")
    parser.add_argument("--pilot", type=int, default=30, help="random configurations before the first plan")
    parser.add_argument(
        "--growth", type=float, default=0.25, help="each round adds at least this share of those measured (0.25)"
    )
    parser.add_argument("--only", help="one material (a key of MATERIALS)")
    args = parser.parse_args()
    started = Run.now()
    results = {}
    for label, (model, truth, interest, phi_i) in MATERIALS.items():
        if args.only and label != args.only:
            continue
        results[label] = run_material(label, model, truth, interest, phi_i, args.batch, args.pilot, args.growth)
    figures, notes = [], []
    for label, result in results.items():
        needed = result["adaptive"][-1][0]
        reached = bool(np.all(result["adaptive"][-1][1] <= result["target"]))
        ratio = result["full"] / needed if reached else 0.0
        entry = compared(
            f"{label}: measurements to reach the full grid's stderr of {', '.join(result['interest'])}",
            needed,
            "measurements",
            "uniform full-hemisphere grid",
            result["full"],
            ratio,
            "grid size ÷ adaptive measurements at equal stderr",
        )
        entry["target"] = {"text": "≥ 2×", "met": ratio >= 2.0}
        figures.append(entry)
        for k, name in enumerate(result["interest"]):
            notes.append(note(f"{label}: {name} stderr of the full grid", result["target"][k]))
            notes.append(note(f"{label}: {name} stderr of the adaptive run", result["adaptive"][-1][1][k]))
        notes.append(
            note(
                f"{label}: curves (measurements: stderr)",
                "uniform "
                + "; ".join(f"{n}: {', '.join(f'{v:.3g}' for v in s)}" for n, s in result["uniform"])
                + " | adaptive "
                + "; ".join(f"{n}: {', '.join(f'{v:.3g}' for v in s)}" for n, s in result["adaptive"]),
            )
        )
        print(f"{label}: {result['full']} uniform vs {needed} adaptive: {ratio:.1f}×")
    image = ROOT / "docs" / "images" / "plan_benchmark.png"
    _plot(results, image)
    print(f"wrote {image.relative_to(ROOT)}")
    Run(
        "bench_plan",
        "Adaptive acquisition (brdffit plan, rounds of the larger of "
        f"{args.batch} and {args.growth:g} × the measurements so far, after a {args.pilot}-configuration pilot) "
        "against a uniform full-hemisphere grid, by simulation with data_synth (2 % noise): the measurements "
        "each needs for the same stderr of the roughness",
        started,
    ).write(figures, notes)


if __name__ == "__main__":
    main()
