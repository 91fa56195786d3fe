"""A first fit from empty caches, with brdffit's compiler options against XLA's defaults, in one run.

    python benchmarks/bench_compile.py [--runs 3]

Each measurement is a fresh process with every cache off (``BRDFFIT_CACHE_DIR=off``,
no ``JAX_COMPILATION_CACHE_DIR``): it fits one model to the same file once (the
first fit: tracing, compilation, solving) and then five more times (warm), and
reports both times and the backend compilation time (``jax.monitoring``).  The
baseline is the same process with ``BRDFFIT_XLA_DEFAULTS=1``, so its programs
compile with XLA:CPU's defaults (the fusion emitters on).  The two variants
alternate, ``--runs`` times each; medians are kept.  It measures the trade of
``brdffit/_xla.py``: a faster first fit (mostly compilation) against a slower
warm one.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, os.path.dirname(__file__))
from _results import Run, compared, note, process_json, uncached_environment  # noqa: E402

MODELS = ("beckmann", "ggx", "beckmann+beckmann")

PROCESS = """
import json, sys, time
import jax.monitoring
import brdffit

compile_seconds = []
jax.monitoring.register_event_duration_secs_listener(
    lambda event, seconds, **_: compile_seconds.append(seconds)
    if event == "/jax/core/compile/backend_compile_duration" else None
)
data = brdffit.read_csv(sys.argv[1])
started = time.perf_counter()
first = brdffit.fit(data, sys.argv[2])
first_seconds = time.perf_counter() - started
started = time.perf_counter()
for _ in range(5):
    warm = brdffit.fit(data, sys.argv[2])
print(json.dumps({
    "first": first_seconds, "compile": sum(compile_seconds), "warm": (time.perf_counter() - started) / 5,
    "values": first.values,
}))
"""


def measure(script: Path, data: Path, model: str, variant: str, env: dict) -> dict:
    return process_json([script, data, model], env | {"BRDFFIT_XLA_DEFAULTS": "1" if variant == "defaults" else "0"})


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3, help="fresh processes per model and variant (median)")
    args = parser.parse_args(argv)
    started = Run.now()
    env = uncached_environment()
    figures, notes = [], []
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        data = folder / "sample.csv"
        synth = [sys.executable, "-m", "brdffit", "synth", "--design", "hemisphere", "--out", str(data), "--quiet"]
        subprocess.run(synth, env=env, check=True)
        script = folder / "first_fit.py"
        script.write_text(PROCESS, encoding="utf-8")
        for model in MODELS:
            runs = {"brdffit": [], "defaults": []}
            for _ in range(args.runs):
                for variant in runs:
                    runs[variant].append(measure(script, data, model, variant, env))
            median = {
                v: {k: statistics.median(r[k] for r in rs) for k in ("first", "compile", "warm")}
                for v, rs in runs.items()
            }
            ours, theirs = median["brdffit"], median["defaults"]
            same = all(
                abs(runs["brdffit"][0]["values"][k] - runs["defaults"][0]["values"][k])
                <= 1e-9 * abs(runs["defaults"][0]["values"][k]) + 1e-12
                for k in runs["defaults"][0]["values"]
            )
            print(
                f"{model:<20} first fit {ours['first']:6.2f} s vs {theirs['first']:6.2f} s "
                f"({theirs['first'] / ours['first']:.2f}×); backend compile {ours['compile']:5.2f} s vs "
                f"{theirs['compile']:5.2f} s; warm {1000 * ours['warm']:6.1f} ms vs {1000 * theirs['warm']:6.1f} ms; "
                f"same parameters: {same}"
            )
            baseline = "the same fit compiled with XLA:CPU's default options"
            figures.append(
                compared(
                    f"{model}: first fit, empty caches",
                    ours["first"],
                    "s",
                    baseline,
                    theirs["first"],
                    theirs["first"] / ours["first"],
                )
            )
            figures.append(
                compared(
                    f"{model}: backend compilation of the first fit",
                    ours["compile"],
                    "s",
                    baseline,
                    theirs["compile"],
                    theirs["compile"] / ours["compile"],
                )
            )
            figures.append(
                compared(
                    f"{model}: warm fit",
                    1000 * ours["warm"],
                    "ms",
                    baseline,
                    1000 * theirs["warm"],
                    theirs["warm"] / ours["warm"],
                )
            )
            notes.append(note(f"{model}: the same parameters (to 1e-9) with both option sets", "yes" if same else "no"))
    notes.append(note("fresh processes per model and variant (median)", args.runs))
    Run(
        "bench_compile",
        "A first fit from empty caches (hemisphere design of brdffit synth) with brdffit's XLA:CPU compiler "
        f"options against XLA's defaults, {args.runs} fresh processes each",
        started,
    ).write(figures, notes)


if __name__ == "__main__":
    main()
