"""``brdffit demo`` as a new user first runs it: a fresh process with empty caches, and again warm.

    python benchmarks/bench_demo.py [--runs 3]

Each run is a fresh process with its own empty ``HOME`` (so empty compilation
caches and stored programs), running ``brdffit demo`` (two worker processes for
the fits), with its phases timed: the fits and ranking (``compare``), the
posterior of the best model (``posterior``, the fits' figures drawn beside it),
and within it the time spent in its compiled log-probability calls (the
evaluation of the walkers' moves, which any sampler of as many moves pays),
and the rest (the posterior's report).  One more run
reuses the last ``HOME``: the demo with warm caches.  The demo runs through the CLI's
``main``, so its caches and CPU devices are set up as ``brdffit demo`` sets them.  The target is the one of
issue 17: the demo within 20 s from empty caches on this machine.  The notes
give the posterior's steps and the process's backend compilation time.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, os.path.dirname(__file__))
from _results import Run, alone, note  # noqa: E402

TARGET_S = 20.0

PROCESS = """
import json, sys, time
started = time.perf_counter()
import brdffit.demo as demo
from pathlib import Path

phases = {}


def timed(name, function):
    def wrapper(*args, **kwargs):
        begin = time.perf_counter()
        try:
            return function(*args, **kwargs)
        finally:
            phases[name] = phases.get(name, 0.0) + time.perf_counter() - begin
    return wrapper


demo.compare = timed("fits", demo.compare)
demo.posterior = timed("posterior", demo.posterior)

# the posterior's compiled log-probability calls: what any sampler of as many walker moves pays
import brdffit.sampling._logprob as logprob

calls = [0]
made = logprob.walker_log_probability


def counted(*args, **kwargs):
    log_prob = timed("log_prob", made(*args, **kwargs))

    def one(theta):
        calls[0] += 1
        return log_prob(theta)

    return one


logprob.walker_log_probability = counted

if __name__ == "__main__":
    imported = time.perf_counter() - started
    from brdffit.cli import main

    assert main(["demo", "--out", sys.argv[1], "--force", "--quiet"]) == 0
    summary = json.loads((Path(sys.argv[1]) / "posterior" / "summary.json").read_text())
    ranking = json.loads((Path(sys.argv[1]) / "ranking.json").read_text())
    print(json.dumps({
        "import": imported, **phases, "calls": calls[0], "best": ranking["ranking"][0]["model"],
        "steps": summary["diagnostics"].get("steps"), "converged": summary["diagnostics"]["converged"],
    }))
"""


def run_once(script: Path, home: Path, env: dict) -> dict:
    out = home / "demo"
    begin = time.perf_counter()
    done = subprocess.run(
        [sys.executable, str(script), str(out)], env=env | {"HOME": str(home)}, capture_output=True, text=True
    )
    wall = time.perf_counter() - begin
    if done.returncode:
        raise SystemExit(f"bench_demo: the demo failed:\n{done.stderr[-3000:]}")
    measured = json.loads(done.stdout.strip().splitlines()[-1])
    measured["wall"] = wall
    measured["rest"] = wall - measured["import"] - measured["fits"] - measured["posterior"]
    return measured


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3, help="fresh processes with empty caches (median)")
    args = parser.parse_args(argv)
    started = Run.now()
    env = {
        k: v
        for k, v in os.environ.items()
        if not k.startswith(("JAX_COMPILATION_CACHE", "JAX_PERSISTENT", "BRDFFIT_", "XLA_FLAGS"))
    }
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        script = folder / "demo_process.py"
        script.write_text(PROCESS, encoding="utf-8")
        cold = []
        for k in range(args.runs):
            home = folder / f"home{k}"
            home.mkdir()
            cold.append(run_once(script, home, env))
            print(
                "empty caches: {wall:5.1f} s (start-up {import:4.1f} s, fits {fits:5.1f} s, posterior "
                "{posterior:5.1f} s (log-probability calls {log_prob:4.1f} s), report {rest:4.1f} s; "
                "{steps} steps)".format(**cold[-1])
            )
        warm = run_once(script, home, env)
        print(
            "warm caches:  {wall:5.1f} s (start-up {import:4.1f} s, fits {fits:5.1f} s, posterior "
            "{posterior:5.1f} s (log-probability calls {log_prob:4.1f} s), report {rest:4.1f} s)".format(**warm)
        )
    phases = ("wall", "import", "fits", "posterior", "log_prob", "rest")
    median = {k: statistics.median(r[k] for r in cold) for k in phases}
    figures = [
        alone(
            "brdffit demo from empty caches (whole process)",
            median["wall"],
            "s",
            target=f"within {TARGET_S:.0f} s",
            met=median["wall"] <= TARGET_S,
        ),
        alone("  of which: start-up (import brdffit.demo)", median["import"], "s"),
        alone("  of which: fitting and ranking the 11 models (2 processes)", median["fits"], "s"),
        alone("  of which: the best model's posterior (the fits' figures drawn beside it)", median["posterior"], "s"),
        alone(
            "    of the posterior: its compiled log-probability calls (the evaluation of every walker move)",
            median["log_prob"],
            "s",
        ),
        alone("  of which: the rest of the report folder (the posterior's report)", median["rest"], "s"),
        alone("brdffit demo with warm caches (whole process)", warm["wall"], "s"),
        # with every program stored, what is left: none of it is compilation
        alone("  of which: start-up", warm["import"], "s"),
        alone("  of which: fitting and ranking the 11 models (2 processes)", warm["fits"], "s"),
        alone("  of which: the best model's posterior", warm["posterior"], "s"),
        alone("    of the posterior: its compiled log-probability calls", warm["log_prob"], "s"),
        alone("  of which: the rest of the report folder", warm["rest"], "s"),
    ]
    notes = [
        note("runs from empty caches (median)", args.runs),
        note("empty caches, each run", ", ".join(f"{r['wall']:.1f}" for r in cold), "s"),
        note("the best model", cold[0]["best"]),
        note("posterior steps (steps='auto')", cold[0]["steps"]),
        note("log-probability calls of the posterior (two half-ensembles a step, and the start)", cold[0]["calls"]),
        note("the posterior converged", "yes" if all(r["converged"] for r in cold) else "no"),
    ]
    Run(
        "bench_demo",
        "brdffit demo as a fresh process with empty caches (its own HOME), its phases timed, and once warm",
        started,
    ).write(figures, notes)


if __name__ == "__main__":
    main()
