"""Time one 3-parameter fit (Beckmann kd, ks, σ) of 3,000 samples: brdffit against
scipy.optimize.least_squares(method="lm") and lmfit on the same data, in one run.

    pip install -e ".[bench]" && python benchmarks/bench_fit.py

The baselines use a numpy implementation of the same model (Beckmann D, exact
Smith G1 with scipy's erfc, separable masking) and the same χ² residuals.
brdffit is timed after compilation, as the whole ``brdffit.fit`` call (data-driven
start, multistart=1, covariance, statistics) and as its solver alone.  The cold
and warm ``brdffit fit`` CLI times use an empty and then a filled JAX persistent
compilation cache.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from _results import Run, alone, compared, note
from scipy.optimize import least_squares
from scipy.special import erfc

import brdffit
import data_synth

TRUTH = {"kd": 0.1, "ks": 0.5, "sigma": 0.2}
START = np.array([0.2, 0.3, 0.35])


def numpy_beckmann(params, wi, wo):
    kd, ks, sigma = params
    h = wi + wo
    h /= np.linalg.norm(h, axis=1, keepdims=True)
    cos_h, cos_i, cos_o = h[:, 2], wi[:, 2], wo[:, 2]
    tan2 = (1 - cos_h**2) / cos_h**2
    d = np.exp(-tan2 / sigma**2) / (np.pi * sigma**2 * cos_h**4)

    def lam(c):
        a = c / (sigma * np.sqrt(1 - c**2))
        return 0.5 * (np.exp(-a * a) / (a * np.sqrt(np.pi)) - erfc(a))

    g = 1 / ((1 + lam(cos_i)) * (1 + lam(cos_o)))
    return kd / np.pi + ks * d * g / (4 * cos_i * cos_o)


def best_of(function, repeat):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        value = function()
        times.append(time.perf_counter() - start)
    return min(times), value


def main():
    started = Run.now()
    design = data_synth.make_design("random", n=3000, distribution="cosine", seed=1).limited(theta_max=85.0)
    data = data_synth.synthesize("beckmann", TRUTH, design, data_synth.Noise(relative=0.01), seed=2)
    run = Run(
        "bench_fit",
        f"One 3-parameter Beckmann fit (kd, ks, σ) of {len(data):,} samples, 1 % noise, χ²: "
        "brdffit.fit against scipy least_squares(lm) and lmfit on the same data, best of 10; "
        "and the brdffit fit CLI from a cold process",
        started,
    )
    wi, wo = data.directions()
    y, sigma_y = data.values, data.stderr
    print(f"{len(data)} samples, 3 parameters, 1 % noise; best of several runs; this machine: {os.cpu_count()} cores")

    residual = lambda p: (numpy_beckmann(p, wi, wo) - y) / sigma_y  # noqa: E731
    t_scipy, sol = best_of(lambda: least_squares(residual, START, method="lm", xtol=1e-10, ftol=1e-10), 10)
    print(f"scipy least_squares(lm)   {t_scipy * 1e3:8.2f} ms   sigma = {sol.x[2]:.6f}  ({sol.nfev} evaluations)")

    try:
        import lmfit

        params = lmfit.Parameters()
        for name, value in zip(("kd", "ks", "sigma"), START):
            params.add(name, value=value, min=0)

        def lmfit_residual(p):
            return residual([p["kd"].value, p["ks"].value, p["sigma"].value])

        t_lmfit, out = best_of(lambda: lmfit.minimize(lmfit_residual, params, method="leastsq"), 10)
        print(f"lmfit minimize(leastsq)   {t_lmfit * 1e3:8.2f} ms   sigma = {out.params['sigma'].value:.6f}")
    except ImportError:
        t_lmfit = None
        print("lmfit                     not installed (pip install lmfit)")

    brdffit.fit(data, "beckmann", multistart=1)  # compile
    t_fit, result = best_of(lambda: brdffit.fit(data, "beckmann", multistart=1), 10)
    print(
        f"brdffit.fit (whole call)  {t_fit * 1e3:8.2f} ms   sigma = {result.values['sigma']:.6f}  "
        f"({result.statistics['steps']} steps)"
    )

    import jax
    import jax.numpy as jnp

    from brdffit.fitting import _layout as fit_module
    from brdffit.fitting import _residuals, _solver

    with jax.enable_x64(True):
        layout = fit_module.Layout(
            result.model,
            tuple(
                (s.name, brdffit.params.transform_for(s, s.lower, s.upper), s.lower, s.upper)
                for s in result.model.param_specs
            ),
            (),
            False,
            False,
        )
        prepared = _residuals.prepare(data, "chi2")
        args = tuple(jnp.asarray(a) for a in prepared.as_args())
        u0 = jnp.asarray(layout.unbounded(dict(zip(("kd", "ks", "sigma"), START))))[None]
        solve = lambda: jax.block_until_ready(  # noqa: E731
            _solver.solve_batch(fit_module.residual_function(layout), u0, args, 1e-10, 1e-12, 100)
        )
        solve()
        t_solver, _ = best_of(solve, 20)
    print(f"brdffit solver alone      {t_solver * 1e3:8.2f} ms")
    print(f"ratio scipy / brdffit.fit    {t_scipy / t_fit:6.2f}×   (solver alone {t_scipy / t_solver:6.2f}×)")
    if t_lmfit:
        print(f"ratio lmfit / brdffit.fit    {t_lmfit / t_fit:6.2f}×   (solver alone {t_lmfit / t_solver:6.2f}×)")

    with tempfile.TemporaryDirectory() as folder:
        csv = Path(folder) / "bench.csv"
        brdffit.write_csv(data, csv)
        env = dict(os.environ, BRDFFIT_CACHE_DIR=str(Path(folder) / "cache"))
        command = [sys.executable, "-m", "brdffit", "fit", str(csv), "--model", "beckmann"]
        cli = {}
        for label in ("cold (empty cache)", "warm (cache filled)"):
            start = time.perf_counter()
            subprocess.run(command, env=env, check=True, capture_output=True)
            cli[label] = time.perf_counter() - start
            print(f"brdffit fit CLI, {label:<20} {cli[label]:6.2f} s")

    scipy_name, lmfit_name = 'scipy least_squares(method="lm"), numpy residuals', "lmfit minimize(leastsq)"
    figures = [
        compared(
            "time per fit, whole brdffit.fit call (data-driven start, covariance, statistics)",
            t_fit * 1e3,
            "ms",
            scipy_name,
            t_scipy * 1e3,
            t_scipy / t_fit,
        )
    ]
    if t_lmfit:
        figures.append(
            compared(
                "time per fit, whole brdffit.fit call", t_fit * 1e3, "ms", lmfit_name, t_lmfit * 1e3, t_lmfit / t_fit
            )
        )
    figures.append(
        compared(
            "time per fit, brdffit's solver alone", t_solver * 1e3, "ms", scipy_name, t_scipy * 1e3, t_scipy / t_solver
        )
    )
    if t_lmfit:
        figures.append(
            compared(
                "time per fit, brdffit's solver alone",
                t_solver * 1e3,
                "ms",
                lmfit_name,
                t_lmfit * 1e3,
                t_lmfit / t_solver,
            )
        )
    figures.append(alone("brdffit fit CLI, cold process, empty caches", cli["cold (empty cache)"], "s"))
    figures.append(alone("brdffit fit CLI, cold process, caches filled", cli["warm (cache filled)"], "s"))
    notes = [
        note("samples", len(data)),
        note("brdffit.fit LM steps", result.statistics["steps"]),
        note("scipy evaluations", sol.nfev),
        note("σ, brdffit", result.values["sigma"]),
        note("σ, scipy", sol.x[2]),
    ]
    if t_lmfit:
        notes.append(note("σ, lmfit", out.params["sigma"].value))
    run.write(figures, notes)


if __name__ == "__main__":
    main()
