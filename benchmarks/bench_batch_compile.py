"""A batch's first fit from empty caches, compiled for compilation against compiled for run, in one run.

    python benchmarks/bench_batch_compile.py [--sizes 32 128] [--models beckmann cook_torrance] [--runs 1]

Each measurement is a fresh process with every cache off (``BRDFFIT_CACHE_DIR=off``,
no ``JAX_COMPILATION_CACHE_DIR``) and one JAX device: it fits a synthetic SVBRDF
stack of SIZE × SIZE texels under 12 lights (``brdffit synth-images``) with
``brdffit.fit_batch`` once (the first fit: tracing, compilation, solving) and
then once more (warm), and reports both times and the backend compilation time
(``jax.monitoring``).  ``compile_for="compile"`` is the single fit's XLA options
(XLA:CPU's loop emitters, ``brdffit/_xla.py``); the baseline is
``compile_for="run"``, XLA's defaults.  It measures the trade behind
``fit_batch(compile_for="auto")`` and its threshold ``QUICK_COMPILE_UP_TO``:
time saved in compilation against time lost in every run.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
from _results import Run, compared, note, process_json, uncached_environment  # noqa: E402

PROCESS = """
import json, sys, time
import jax, jax.monitoring
import numpy as np
import brdffit
from brdffit.svbrdf import load_stack, read_stack, stack_problems

compile_seconds = []
jax.monitoring.register_event_duration_secs_listener(
    lambda event, seconds, **_: compile_seconds.append(seconds)
    if event == "/jax/core/compile/backend_compile_duration" else None
)
stack = load_stack(sys.argv[1])
problems = stack_problems(stack, read_stack(stack)[0])
started = time.perf_counter()
first = brdffit.fit_batch(problems, sys.argv[2], compile_for=sys.argv[3])
first_seconds = time.perf_counter() - started
started = time.perf_counter()
brdffit.fit_batch(problems, sys.argv[2], compile_for=sys.argv[3])
print(json.dumps({
    "first": first_seconds, "compile": sum(compile_seconds), "warm": time.perf_counter() - started,
    "values": first.values.tolist(), "stderr": first.stderr.tolist(), "status": first.status.tolist(),
    "compiled_for": first.statistics["compiled_for"],
}))
"""


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[32, 128], help="texels along a side (default 32 128)")
    parser.add_argument("--models", nargs="+", default=["beckmann", "cook_torrance"], help="models")
    parser.add_argument("--runs", type=int, default=1, help="fresh processes per case and variant (median)")
    args = parser.parse_args(argv)
    started = Run.now()
    env = uncached_environment(XLA_FLAGS="")
    figures, notes = [], []
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        script = folder / "first_fit.py"
        script.write_text(PROCESS, encoding="utf-8")
        for size in args.sizes:
            for model in args.models:
                out = folder / f"{model}-{size}"
                synth = [sys.executable, "-m", "brdffit", "synth-images", "--out", str(out), "--size", str(size)]
                synth += ["--lights", "12", "--model", model, "--noise", "0.01"]
                subprocess.run(synth, env=env, check=True, capture_output=True)
                runs = {"compile": [], "run": []}
                for _ in range(args.runs):
                    for variant in runs:
                        runs[variant].append(process_json([script, out / "stack.toml", model, variant], env))
                median = {
                    v: {k: statistics.median(r[k] for r in rs) for k in ("first", "compile", "warm")}
                    for v, rs in runs.items()
                }
                ours, theirs = median["compile"], median["run"]
                quick, default = runs["compile"][0], runs["run"][0]
                values, stderr = (np.asarray(default[k], float) for k in ("values", "stderr"))
                # in units of the default fit's standard error: a texel on a flat ridge (CT's ks–f0) may stop
                # at another point of it within LM's tolerance
                usable = np.isfinite(stderr) & (stderr > 0)
                z = np.abs(np.asarray(quick["values"], float) - values) / np.where(usable, stderr, np.inf)
                differ = int(np.sum(np.nanmax(z, axis=1) > 0.01))
                unmeasured = int(np.sum(~usable.all(axis=1)))
                same_status = int(np.sum(np.asarray(quick["status"]) == np.asarray(default["status"])))
                case = f"{model}, {size * size:,} texels"
                print(
                    f"{case:<28} first fit {ours['first']:6.2f} s vs {theirs['first']:6.2f} s; backend compile "
                    f"{ours['compile']:5.2f} s vs {theirs['compile']:5.2f} s; warm {ours['warm']:6.3f} s vs "
                    f"{theirs['warm']:6.3f} s; {differ} texels differ by > 0.01 stderr; "
                    f"{same_status:,} have the same status"
                )
                baseline = 'the same batch with compile_for="run" (XLA\'s defaults)'
                for label, key in (("first fit", "first"), ("warm fit", "warm")):
                    ratio = theirs[key] / ours[key]
                    figures.append(compared(f"{case}: {label}", ours[key], "s", baseline, theirs[key], ratio))
                notes.append(
                    note(
                        f"{case}: backend compilation, compile / run",
                        f"{ours['compile']:.2f} / {theirs['compile']:.2f} s",
                    )
                )
                notes.append(
                    note(f"{case}: texels whose values differ by more than 0.01 of a finite standard error", differ)
                )
                notes.append(note(f"{case}: texels of the same status", same_status))
                notes.append(
                    note(
                        f"{case}: texels with a parameter of no finite standard error (that parameter not compared)",
                        unmeasured,
                    )
                )
    notes.append(note("fresh processes per case and variant (median)", args.runs))
    Run(
        "bench_batch_compile",
        'A batch\'s first fit from empty caches (a synthetic stack, 12 lights) with fit_batch(compile_for="compile") '
        'against compile_for="run" (XLA\'s defaults), fresh processes',
        started,
    ).write(figures, notes)


if __name__ == "__main__":
    main()
