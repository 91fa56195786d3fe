"""Posterior roughness intervals of the 100 MERL materials (NBRDF stand-ins): Cook–Torrance and GGX + diffuse.

    python benchmarks/merl_intervals.py [--materials N | --only a,b,c] [--out docs/real_materials]
                                        [--steps auto] [--seed 0] [--jobs 2] [--report-only]

Each material's NBRDF is measured over the design below without added noise,
and each model's posterior sampled with ``brdffit.posterior`` (lognormal
likelihood, its scale sampled; see ``brdffit/datasets/intervals.py`` for what
the intervals mean).  Writes ``OUT/intervals.csv`` after every material (a
stopped run continues where it stopped: rerun the same command) and, at the
end, the forest plot ``OUT/intervals.png`` and the page ``OUT/intervals.md``
(generated from the CSV).  The whole table is hours of
sampling on two cores; a three-material version runs in the tests.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from brdffit.datasets import intervals, measure, names
from brdffit.datasets.comparison import merl_design
from brdffit.geometry import spherical_angles

#: a MERL-like grid: 32 θh (dense near the highlight) × 8 θd × 8 φd, a golden-angle φh, θi and θo ≤ 80°:
#: an eighth of the (32, 16, 16) grid of the published-fit comparison (1,278 RGB samples)
DESIGN = (32, 8, 8)


def angles():
    """(θi, φi, θo, φo) in degrees of ``DESIGN``."""
    wi, wo = merl_design(*DESIGN)
    (ti, pi), (to, po) = spherical_angles(wi), spherical_angles(wo)
    return tuple(np.rad2deg(np.asarray(a)) for a in (ti, pi, to, po))


def measure_material(material: str):
    """The NBRDF stand-in of a MERL material over ``DESIGN``, without added noise."""
    return measure(f"merl/{material}", *angles(), design={"kind": "merl", "sizes": list(DESIGN), "theta_max": 80.0})


def header(steps) -> str:
    return (
        "Posterior intervals of the MERL materials' NBRDF stand-ins (benchmarks/merl_intervals.py).\n"
        f"Design: MERL-like (θh, θd, φd) grid {'×'.join(map(str, DESIGN))}, θ ≤ 80° ({len(angles()[0])} RGB "
        "samples), no added noise.\n"
        f"Likelihood: lognormal, its scale sampled (misfit_scale = exp(median ln_sigma)); default priors; "
        f"32 walkers, steps={steps}.\n"
        "Intervals: central 68 % (q16–q84) and 95 % (q2.5–q97.5), given the stand-in, the design and the "
        "likelihood; not the MERL scans' measurement error."
    )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--materials", type=int, default=None, help="the first N MERL materials (default all 100)")
    parser.add_argument("--only", default=None, help="comma-separated MERL material names")
    parser.add_argument("--out", default="docs/real_materials", help="folder for intervals.csv, .png and .md")
    parser.add_argument("--steps", default="auto", help="posterior steps (default auto)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--jobs", type=int, default=1, help="materials sampled at once, a process each (default 1)")
    parser.add_argument(
        "--report-only", action="store_true", help="write the plot and the page from OUT/intervals.csv; sample nothing"
    )
    args = parser.parse_args(argv)
    merl = [n.split("/", 1)[1] for n in names() if n.startswith("merl/")]
    materials = args.only.split(",") if args.only else merl[: args.materials]
    unknown = sorted(set(materials) - set(merl))
    if unknown:
        print(f"merl_intervals: unknown MERL material(s) {', '.join(unknown)}", file=sys.stderr)
        return 2
    steps = args.steps if args.steps == "auto" else int(args.steps)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    if args.report_only and not (out / "intervals.csv").exists():
        print(f"merl_intervals: {out / 'intervals.csv'}: no table to report", file=sys.stderr)
        return 2
    intervals.run(
        [] if args.report_only else materials,
        measure_material,
        out / "intervals.csv",
        steps=steps,
        seed=args.seed,
        jobs=args.jobs,
        header=header(steps),
        say=lambda line: print(line, flush=True),
    )
    rows = intervals.read_rows(out / "intervals.csv")  # the plot and the page show what the CSV holds
    intervals.plot_forest(rows, out / "intervals.png")
    design = (
        f"a MERL-like (θh, θd, φd) grid {'×'.join(map(str, DESIGN))} (θh dense near the highlight, a golden-angle "
        f"φh), θi and θo ≤ 80°: {len(angles()[0])} RGB samples of the stand-in, no added noise."
    )
    command = "python benchmarks/merl_intervals.py --jobs 2" + (f" --steps {steps}" if steps != "auto" else "")
    intervals.write_page(rows, out / "intervals.md", design=design, command=command, total=len(materials))
    pairs = {(r["material"], r["model"]): r["converged"] for r in rows}
    print(
        f"{len({m for m, _ in pairs})} materials, {len(pairs)} posteriors, {sum(pairs.values())} converged; "
        f"{time.perf_counter() - started:.0f} s; wrote intervals.csv, intervals.png and intervals.md in {out}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
