"""Each ``brdffit`` command as a whole process, beside a numpy process and a scipy fitting process, in one run.

    python benchmarks/bench_cli.py [--runs 7]

Every command is started ``--runs`` times as a new process (the median wall
time is kept, after one unrecorded start that warms the OS file cache).  The
baselines are ``python -c "import numpy"`` and a hand-rolled scipy script
that reads the same CSV with ``numpy.loadtxt`` and fits the same model
(Beckmann kd, ks, σ; exact Smith G1 with scipy's erfc; χ² residuals) with
``scipy.optimize.least_squares(method="lm")``: what a user would otherwise
write.  ``brdffit fit`` runs with warm caches (its compilation cache and
exported solver filled by a first run, in a temporary ``BRDFFIT_CACHE_DIR``),
its plot turned off (``--no-plot``), as the scipy script draws none.

Targets (the ratios in one run): ``brdffit models`` within 2× of the numpy
process; ``brdffit fit FILE --model beckmann`` (4,000 samples, warm caches)
within 1.5× of the scipy process.  The commands that need no JAX are also
checked not to import it (``python -X importtime``).  A third baseline is the
floor of any JAX fit process: ``import jax, scipy.linalg`` and the CPU backend
started, which ``brdffit fit`` cannot go below; the run prints how much of the
fit's time lies above it and how much the 1.5× target leaves.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, os.path.dirname(__file__))
from _results import Run, compared, note  # noqa: E402

SCIPY_FIT = """
import sys
import numpy as np
from scipy.optimize import least_squares
from scipy.special import erfc

rows = [line for line in open(sys.argv[1], encoding="utf-8") if not line.startswith("#")]
names = rows[0].strip().split(",")
data = np.loadtxt(rows[1:], delimiter=",")
col = {name: data[:, k] for k, name in enumerate(names)}


def unit(theta, phi):
    t, p = np.radians(theta), np.radians(phi)
    return np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], axis=1)


wi, wo = unit(col["theta_i"], col["phi_i"]), unit(col["theta_o"], col["phi_o"])
y, s = col["value"], col["stderr"]


def model(p):
    kd, ks, sigma = p
    h = wi + wo
    h = h / np.linalg.norm(h, axis=1, keepdims=True)
    ch, ci, co = h[:, 2], wi[:, 2], wo[:, 2]
    d = np.exp(-(1 - ch**2) / ch**2 / sigma**2) / (np.pi * sigma**2 * ch**4)

    def lam(c):
        a = c / (sigma * np.sqrt(1 - c**2))
        return 0.5 * (np.exp(-a * a) / (a * np.sqrt(np.pi)) - erfc(a))

    g = 1 / ((1 + lam(ci)) * (1 + lam(co)))
    return kd / np.pi + ks * d * g / (4 * ci * co)


fit = least_squares(lambda p: (model(p) - y) / s, [0.2, 0.3, 0.35], method="lm", xtol=1e-10, ftol=1e-10)
jac = fit.jac
stderr = np.sqrt(np.diag(np.linalg.inv(jac.T @ jac)))
print("sigma", fit.x[2], "+-", stderr[2], "chi2", float(fit.fun @ fit.fun))
"""

NUMPY_PROCESS = 'python -c "import numpy"'
# What any process that fits with JAX on a CPU pays before its first line of fitting: importing JAX,
# starting its CPU backend, and scipy.linalg, which jaxlib's LAPACK kernels take their routines from
# (imported at the first linear solve).  The fit's target is judged against it too.
FLOOR = "import jax, scipy.linalg; jax.config.update('jax_enable_x64', True); jax.devices()"
FLOOR_PROCESS = 'python -c "import jax, scipy.linalg; jax.devices()" (x64)'

# (label, arguments after ``brdffit``)
COMMANDS = (
    ("brdffit --help", ["--help"]),
    ("brdffit models", ["models"]),
    ("brdffit models ggx", ["models", "ggx"]),
    ("brdffit synth --help", ["synth", "--help"]),
    ("brdffit convert --help", ["convert", "--help"]),
    ("brdffit show FILE --no-plot", ["show", "{file}", "--no-plot"]),
    ("brdffit fit FILE --model beckmann (warm)", ["fit", "{file}", "--model", "beckmann"]),
)


def median_time(argv, runs, env) -> float:
    """The median wall time of ``runs`` processes (one unrecorded start first)."""
    times = []
    for k in range(runs + 1):
        started = time.perf_counter()
        subprocess.run(argv, env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        if k:
            times.append(time.perf_counter() - started)
    return statistics.median(times)


def imports_jax(argv, env) -> bool:
    """Whether the process imports JAX (from ``python -X importtime``)."""
    out = subprocess.run([sys.executable, "-X", "importtime", *argv[1:]], env=env, capture_output=True, text=True)
    return any(line.split("|")[-1].strip() == "jax" for line in out.stderr.splitlines() if line.count("|") == 2)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=7, help="timed processes per command (default 7; median)")
    parser.add_argument("--samples", type=int, default=4000, help="samples in the file fitted (default 4,000)")
    args = parser.parse_args(argv)
    started = Run.now()
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        env = {**os.environ, "BRDFFIT_CACHE_DIR": str(folder / "cache"), "PYTHONDONTWRITEBYTECODE": "1"}
        env.pop("JAX_NUM_CPU_DEVICES", None)
        data = folder / "beckmann.csv"
        brdffit = [sys.executable, "-m", "brdffit"]
        synth = ["synth", "--model", "beckmann", "--design", "random", "--n", str(args.samples), "--seed", "1"]
        subprocess.run([*brdffit, *synth, "--out", str(data), "--quiet"], env=env, check=True)
        script = folder / "scipy_fit.py"
        script.write_text(SCIPY_FIT, encoding="utf-8")
        check = subprocess.run([sys.executable, str(script), str(data)], capture_output=True, text=True, check=True)
        print(f"scipy script: {check.stdout.strip()}")
        t_numpy = median_time([sys.executable, "-c", "import numpy"], args.runs, env)
        t_scipy = median_time([sys.executable, str(script), str(data)], args.runs, env)
        t_floor = median_time([sys.executable, "-c", FLOOR], args.runs, env)
        print(f"{NUMPY_PROCESS:<44} {t_numpy:7.3f} s")
        print(f"{'scipy least_squares script (same file)':<44} {t_scipy:7.3f} s")
        print(f"{'JAX floor (import jax, scipy.linalg; CPU)':<44} {t_floor:7.3f} s")
        times, jax_free = {}, {}
        for label, command in COMMANDS:
            argv_ = [*brdffit, *(part.format(file=data) for part in command)]
            times[label] = median_time(argv_, args.runs, env)  # the first, unrecorded run fills the caches
            jax_free[label] = not imports_jax(argv_, env)
            print(f"{label:<44} {times[label]:7.3f} s   {'no JAX' if jax_free[label] else 'imports JAX'}")
    t_models = times["brdffit models"]
    t_fit = times["brdffit fit FILE --model beckmann (warm)"]
    models_met, fit_met = t_models <= 2 * t_numpy, t_fit <= 1.5 * t_scipy
    print(
        f"ratio models / numpy process   {t_models / t_numpy:5.2f}×  (target ≤ 2: {'met' if models_met else 'not met'})"
    )
    print(f"ratio fit / scipy process      {t_fit / t_scipy:5.2f}×  (target ≤ 1.5: {'met' if fit_met else 'not met'})")
    print(
        f"ratio JAX floor / scipy        {t_floor / t_scipy:5.2f}×  (the fit beyond the floor: "
        f"{t_fit - t_floor:.2f} s; the target leaves {1.5 * t_scipy - t_floor:.2f} s)"
    )
    figures = []
    for label, baseline, t_base, target in (
        ("brdffit models", NUMPY_PROCESS, t_numpy, ("within 2× of the numpy process, speed-up ≥ 0.5", models_met)),
        ("brdffit fit FILE --model beckmann (warm)", "scipy least_squares script", t_scipy, None),
    ):
        figure = compared(f"{label}, whole process", times[label], "s", baseline, t_base, t_base / times[label])
        if target is None:
            target = ("within 1.5× of the scipy process, speed-up ≥ 0.67", fit_met)
        figure["target"] = {"text": target[0], "met": bool(target[1])}
        figures.append(figure)
    for label, _ in COMMANDS:
        if label not in ("brdffit models", "brdffit fit FILE --model beckmann (warm)"):
            figures.append(
                compared(
                    f"{label}, whole process",
                    times[label],
                    "s",
                    NUMPY_PROCESS,
                    t_numpy,
                    t_numpy / times[label],
                )
            )
    figures.append(
        compared(
            f"{FLOOR_PROCESS}, whole process: the floor of any JAX fit process",
            t_floor,
            "s",
            "scipy least_squares script",
            t_scipy,
            t_scipy / t_floor,
        )
    )
    notes = [note(f"{label}: imports JAX", "no" if jax_free[label] else "yes") for label, _ in COMMANDS]
    notes += [
        note("brdffit fit (warm) beyond the JAX floor", round(t_fit - t_floor, 3), "s"),
        note("time the 1.5× target leaves beyond the JAX floor", round(1.5 * t_scipy - t_floor, 3), "s"),
    ]
    notes += [note("timed processes per command (median)", args.runs), note("samples in the fitted file", args.samples)]
    run = Run(
        "bench_cli",
        "Each brdffit command as a whole process (median of "
        f"{args.runs}), beside a numpy process and a scipy least_squares script fitting the same "
        f"{args.samples:,}-sample file",
        started,
    )
    run.write(figures, notes)


if __name__ == "__main__":
    main()
