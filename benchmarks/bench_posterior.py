"""emcee with brdffit's jitted log-probability against a numpy-vectorised one, in one run.

    pip install -e ".[bench]" && python benchmarks/bench_posterior.py [STEPS] [--devices N]

32 walkers × 5,000 steps (default) on 3,000 samples of a 3-parameter Beckmann
model (kd, ks, σ; exact Smith masking; Gaussian likelihood with stderr; the
same priors), same emcee settings and seed.  It also times the
log-probability calls alone, so the rest is emcee's per-step Python cost.

brdffit runs as :func:`brdffit.posterior` does: the walkers on one JAX
device (see ``SHARD_WALKERS_ON_CPU`` in ``brdffit/sampling/_logprob.py``), the
data compiled in as constants for a run this long (``CONSTANT_DATA_FROM``),
XLA's YNNPACK reduction off (``_CPU_COMPILER_OPTIONS``), and emcee run inside
:func:`brdffit.devices.one_core` — the numpy baseline too, which runs on
one core anyway.  ``--devices 1`` keeps JAX's single CPU device instead of
the CLI's one per core.
"""

from __future__ import annotations

import argparse
import time

import emcee
import jax
import numpy as np
from _results import Run, alone, compared, note
from scipy.special import erfc

import brdffit
import data_synth
from brdffit.fitting import Layout
from brdffit.sampling import CONSTANT_DATA_FROM, Target, default_prior, walker_log_probability
from brdffit.sampling._logprob import likelihood_arguments


def main(steps: int = 5000, walkers: int = 32):
    started_run = Run.now()
    design = data_synth.make_design("random", n=3000, distribution="cosine", seed=1).limited(theta_max=85.0)
    data = data_synth.synthesize(
        "beckmann", {"kd": 0.1, "ks": 0.5, "sigma": 0.2}, design, data_synth.Noise(relative=0.01), seed=2
    )
    wi, wo = data.directions()
    y, s = data.values, data.stderr

    def numpy_log_prob(theta):  # (W, 3) -> (W,)
        kd, ks, sigma = (theta[:, i : i + 1] for i in range(3))
        h = wi + wo
        h = h / np.linalg.norm(h, axis=1, keepdims=True)
        cos_h, cos_i, cos_o = h[:, 2], wi[:, 2], wo[:, 2]
        with np.errstate(all="ignore"):
            d = np.exp(-(1 - cos_h**2) / cos_h**2 / sigma**2) / (np.pi * sigma**2 * cos_h**4)

            def lam(c):
                a = c / (sigma * np.sqrt(1 - c**2))
                return 0.5 * (np.exp(-a * a) / (a * np.sqrt(np.pi)) - erfc(a))

            f = kd / np.pi + ks * d / ((1 + lam(cos_i)) * (1 + lam(cos_o))) / (4 * cos_i * cos_o)
            log_like = -0.5 * np.sum(((f - y) / s) ** 2, axis=1)
        inside = (
            (kd[:, 0] >= 0)
            & (kd[:, 0] <= 1)
            & (ks[:, 0] >= 0)
            & (ks[:, 0] <= 100)
            & (sigma[:, 0] >= 1e-3)
            & (sigma[:, 0] <= 2)
        )
        return np.where(inside, log_like - np.log(np.abs(sigma[:, 0])), -np.inf)

    with jax.enable_x64(True):
        model = brdffit.models.get("beckmann")
        bounds = {p.name: (p.lower, p.upper) for p in model.param_specs}
        priors = {p.name: default_prior(p, p.lower, p.upper) for p in model.param_specs}
        layout = Layout(
            model,
            tuple((n, "identity", *priors[n].support(*bounds[n])) for n in priors),
            (),
            False,
            False,
            natural=True,
        )
        target = Target(layout, tuple((n, priors[n], *bounds[n]) for n in priors), "gaussian", False, 4.0, False)
        prepared, args = likelihood_arguments(data, "gaussian", False, None)
        # as brdffit.posterior chooses: the data as constants of the program for a run this long
        jax_log_prob = walker_log_probability(target, args, prepared.n_values * steps >= CONSTANT_DATA_FROM)

        start = np.array([0.1, 0.5, 0.2]) + 1e-4 * np.random.default_rng(0).standard_normal((walkers, 3))
        a, b = jax_log_prob(start), numpy_log_prob(start)
        print(
            f"{len(data)} samples, {walkers} walkers × {steps} steps; brdffit on {len(jax.devices())} JAX "
            f"device(s); max |Δ log p| jax vs numpy at the start: {np.max(np.abs(a - b)):.2e}"
        )
        jax_log_prob(start[: walkers // 2])  # compile both batch shapes emcee uses

        results, shares, per_call, acceptance, python_s = {}, {}, {}, {}, {}
        for name, function in (("numpy-vectorised", numpy_log_prob), ("brdffit jitted", jax_log_prob)):
            calls = {"n": 0, "t": 0.0}

            def timed(theta, function=function, calls=calls):
                t = time.perf_counter()
                out = function(theta)
                calls["t"] += time.perf_counter() - t
                calls["n"] += 1
                return out

            sampler = emcee.EnsembleSampler(walkers, 3, timed, vectorize=True)
            sampler.random_state = np.random.RandomState(1).get_state()
            t = time.perf_counter()
            with brdffit.devices.one_core():  # as brdffit.posterior runs emcee
                sampler.run_mcmc(start, steps, progress=False)
            total = time.perf_counter() - t
            results[name] = total
            print(
                f"{name:<18} {total:7.2f} s end to end; log-prob {calls['t']:6.2f} s over {calls['n']} calls "
                f"({1e3 * calls['t'] / calls['n']:.3f} ms each); emcee's own Python {total - calls['t']:5.2f} s; "
                f"acceptance {np.mean(sampler.acceptance_fraction):.3f}"
            )
            shares[name] = calls["t"] / total
            per_call[name] = 1e3 * calls["t"] / calls["n"]
            acceptance[name] = float(np.mean(sampler.acceptance_fraction))
            python_s[name] = total - calls["t"]
        print(f"speed-up end to end: {results['numpy-vectorised'] / results['brdffit jitted']:.2f}×")
        print(
            "where the time goes: "
            + "; ".join(
                f"{name} {100 * share:.0f} % in the log-probability, {100 * (1 - share):.0f} % in emcee's own Python"
                for name, share in shares.items()
            )
        )

        numpy_name, ours = "numpy-vectorised log-probability, same emcee settings", "brdffit jitted"
        run = Run(
            "bench_posterior",
            f"emcee, {walkers} walkers × {steps:,} steps on {len(data):,} samples of a "
            "3-parameter Beckmann model: brdffit's jitted log-probability against a "
            "numpy-vectorised one, same settings and seed",
            started_run,
        )
        run.write(
            [
                compared(
                    "emcee run, end to end",
                    results[ours],
                    "s",
                    numpy_name,
                    results["numpy-vectorised"],
                    results["numpy-vectorised"] / results[ours],
                ),
                compared(
                    f"log-probability, mean time per call (emcee calls it on {walkers // 2} walkers)",
                    per_call[ours],
                    "ms",
                    numpy_name,
                    per_call["numpy-vectorised"],
                    per_call["numpy-vectorised"] / per_call[ours],
                ),
                alone("emcee's own Python in the run", python_s[ours], "s"),
            ],
            [
                note("walkers", walkers),
                note("steps", steps),
                note("samples", len(data)),
                note("JAX devices", len(jax.devices())),
                note("max |Δ log p| jax vs numpy at the start", float(np.max(np.abs(a - b)))),
                note("share of brdffit's run in the log-probability", 100 * shares[ours], "%"),
                note("share of numpy's run in the log-probability", 100 * shares["numpy-vectorised"], "%"),
                note("emcee's own Python in numpy's run", python_s["numpy-vectorised"], "s"),
                note("acceptance fraction, brdffit", acceptance[ours]),
                note("acceptance fraction, numpy", acceptance["numpy-vectorised"]),
            ],
        )


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("steps", nargs="?", type=int, default=5000)
    parser.add_argument("--devices", type=int, default=None, help="JAX CPU devices (default: one per core)")
    options = parser.parse_args()
    brdffit.use_cpu_cores(options.devices)
    main(options.steps)
