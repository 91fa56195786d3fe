"""Batched fitting throughput: brdffit.fit_batch against scipy.optimize.least_squares(method="lm")
in a Python loop, on the same texel problems, in one run.

    pip install -e ".[bench]" && python benchmarks/bench_batch.py [--n 10000] [--scipy 2000] [--devices N]

Problems: the Beckmann + diffuse model (kd, ks, σ; exact Smith masking), 64
samples each (a cosine-weighted random design, one per problem), truths drawn
uniformly (kd 0.05–0.5, ks 0.2–1, σ 0.08–0.5), 1 % relative noise, χ² residuals
with stderr.  scipy fits a numpy implementation of the same model from the same
starts as brdffit (its grid starts), on the first ``--scipy`` problems (its rate
is steady, so a subset measures it); both are timed after compilation.  The
recovered values are compared problem by problem, in units of the standard error.
Peak memory is the process's peak resident set growth during the batched fit.
brdffit runs as the CLI does, the CPU split into one JAX device per core and the
batch sharded over them (``--devices 1``: one device); scipy's loop runs on one core.
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np
from scipy.optimize import least_squares

import brdffit
import data_synth
from brdffit.geometry import directions_from_degrees

sys.path.insert(0, os.path.dirname(__file__))
from _results import Run, alone, compared, counts, note  # noqa: E402
from bench_fit import numpy_beckmann  # noqa: E402  the same numpy model as the single-fit benchmark


def make_problems(n_problems: int, n_samples: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    model = brdffit.models.get("beckmann")
    wi = np.empty((n_problems, n_samples, 3))
    wo = np.empty_like(wi)
    for b in range(n_problems):
        design = data_synth.make_design("random", n=n_samples + 16, distribution="cosine", seed=seed + b)
        design = design.limited(theta_max=85.0)
        d_i, d_o = directions_from_degrees(design.theta_i, design.phi_i, design.theta_o, design.phi_o)
        wi[b], wo[b] = np.asarray(d_i)[:n_samples], np.asarray(d_o)[:n_samples]
    truth = np.stack(
        [rng.uniform(0.05, 0.5, n_problems), rng.uniform(0.2, 1.0, n_problems), rng.uniform(0.08, 0.5, n_problems)],
        axis=1,
    )
    with jax.enable_x64(True):
        brdf = jax.jit(jax.vmap(lambda p, a, b: model.brdf({"kd": p[0], "ks": p[1], "sigma": p[2]}, a, b)))
        clean = np.asarray(brdf(jnp.asarray(truth), jnp.asarray(wi), jnp.asarray(wo)))
    stderr = 0.01 * clean + 1e-6
    values = clean + stderr * rng.standard_normal(clean.shape)
    return wi, wo, values, stderr, truth


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=10_000, help="problems (default 10,000)")
    parser.add_argument("--samples", type=int, default=64, help="samples per problem (default 64)")
    parser.add_argument("--scipy", type=int, default=2_000, help="problems scipy fits (default 2,000)")
    parser.add_argument(
        "--devices",
        type=int,
        default=None,
        help="JAX CPU devices, as the CLI sets them (default: one per core; 1: JAX's single device)",
    )
    args = parser.parse_args()
    started_run = Run.now()
    brdffit.use_cpu_cores(args.devices)  # before any JAX operation

    wi, wo, values, stderr, truth = make_problems(args.n, args.samples)
    problems = brdffit.problems_from_arrays(wi, wo, values, stderr=stderr)
    print(
        f"{args.n:,} problems × {args.samples} samples, Beckmann + diffuse (3 parameters), 1 % noise, χ²; "
        f"{os.cpu_count()} cores, {len(jax.devices())} JAX device(s)"
    )

    started = time.perf_counter()
    brdffit.fit_batch(problems, "beckmann")  # compile every shape the timed call uses
    first_call = time.perf_counter() - started
    print(f"brdffit first call   {first_call:8.2f} s   (with compilation)")
    before = peak_rss_mb()
    started = time.perf_counter()
    result = brdffit.fit_batch(problems, "beckmann")
    seconds = time.perf_counter() - started
    peak = peak_rss_mb() - before
    rate = args.n / seconds
    print(f"brdffit.fit_batch    {seconds:8.2f} s   {rate:10,.0f} fits/s   status {result.status_counts()}")
    print(
        f"                     steps median {np.median(result.steps):.0f}, max {result.steps.max()}; "
        f"peak memory growth {peak:.0f} MB ({peak * 1e4 / args.n:.0f} MB per 10⁴ problems)"
    )
    print(
        f"                     σ recovered: median |σ/σ_true − 1| = "
        f"{np.median(np.abs(result['sigma'] / truth[:, 2] - 1)):.2e}"
    )

    count = min(args.scipy, args.n)
    scipy_values = np.empty((count, 3))
    started = time.perf_counter()
    for b in range(count):
        residual = lambda p, b=b: (numpy_beckmann(p, wi[b], wo[b]) - values[b]) / stderr[b]  # noqa: E731
        scipy_values[b] = least_squares(residual, result.starts[b], method="lm", xtol=1e-10, ftol=1e-10).x
    scipy_seconds = time.perf_counter() - started
    scipy_rate = count / scipy_seconds
    print(f"scipy lm, loop       {scipy_seconds:8.2f} s   {scipy_rate:10,.0f} fits/s   ({count:,} problems)")
    difference = np.abs(scipy_values - result.values[:count]) / result.stderr[:count]
    print(
        f"agreement            max |brdffit − scipy| / stderr = {np.nanmax(difference):.2e} "
        f"(median {np.nanmedian(difference):.1e})"
    )
    print(f"ratio brdffit / scipy throughput   {rate / scipy_rate:6.1f}×")

    run = Run(
        "bench_batch",
        f"Batched fitting throughput: brdffit.fit_batch over {args.n:,} problems × "
        f"{args.samples} samples (Beckmann + diffuse, 1 % noise, χ²) against a Python loop of "
        f"scipy least_squares(lm) from the same starts on {count:,} of them",
        started_run,
    )
    run.write(
        [
            compared(
                f"throughput, brdffit on {len(jax.devices())} JAX device(s)",
                rate,
                "fits/s",
                'scipy least_squares(method="lm") in a Python loop, one core',
                scipy_rate,
                rate / scipy_rate,
            ),
            alone(f"brdffit.fit_batch, {args.n:,} problems", seconds, "s"),
            alone("brdffit.fit_batch, first call (with compilation)", first_call, "s"),
            alone("peak resident memory growth per 10⁴ problems", peak * 1e4 / args.n, "MB"),
        ],
        [
            note("problems", args.n),
            note("samples per problem", args.samples),
            note("problems scipy fits", count),
            note("JAX devices", len(jax.devices())),
            note("status", counts(result.status_counts())),
            note("LM steps, median", float(np.median(result.steps))),
            note("LM steps, max", int(result.steps.max())),
            note("median |σ/σ_true − 1|", 100 * float(np.median(np.abs(result["sigma"] / truth[:, 2] - 1))), "%"),
            note("max |brdffit − scipy| / stderr", float(np.nanmax(difference))),
            note("median |brdffit − scipy| / stderr", float(np.nanmedian(difference))),
        ],
    )


if __name__ == "__main__":
    main()
