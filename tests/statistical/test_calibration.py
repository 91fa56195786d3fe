"""Posterior calibration: credible intervals of the roughness cover the truth as often as they claim.

Each dataset is a fresh noise draw (3 % relative noise with stderr) of one
Beckmann truth on one in-plane design; σ is sampled with kd and ks held at
the truth.  Over N datasets the coverage of a central interval of level p
has a binomial sd of sqrt(p(1 − p)/N).

- Slow (N = 400, 8 walkers × 2,000 steps each): 68 % ± 6 % and 95 % ± 4 %,
  as the issue asks (2.6 and 3.7 sd at N = 400).
- Slow, every parameter sampled (kd, ks and σ; N = 200, 16 walkers × 2,000
  steps, seeds 7000–7199): 68 % ± 6 % and 95 % ± 4 %.  Measured: 68.0 % and
  95.0 % (LM ±1 stderr on the same datasets: 67.5 %), 542 s.  An earlier
  run with 8 walkers over 120 datasets had given 60 %.
- Quick (N = 30, 4 walkers × 800 steps): within 3 sd of 68 % and of 95 %.
  Slow as well since 2026-12-16 (a minute of sampling on 2 cores); the default
  selection checks the sampler against a closed-form posterior instead
  (``tests/unit/test_posterior.py::test_known_linear_gaussian_posterior``).

Measured, and worth knowing: N = 200 from the same first seed gave 61 % for
the 68 % interval, 2.1 sd low.  The Levenberg–Marquardt ±1 stderr on the
same 200 datasets also covered 61 %; on seeds 3000–3199 it covered 68 %.  So
it was that block of noise draws, not the sampler.  This is why the slow test
uses N = 400, where the issue's ± 6 % band is 2.6 sd.
"""

import numpy as np
import pytest

import data_synth
from brdffit.sampling import posterior

DESIGN = data_synth.make_design("in_plane", theta_i=[10, 30, 50, 70], step=4.0, theta_max=80.0, retro_hole=3.0)
TRUTH = {"kd": 0.15, "ks": 0.6, "sigma": 0.25}


def _coverage(n, first_seed, hold_albedos, walkers=4, steps=800):
    hits68, hits95 = [], []
    priors = {"kd": TRUTH["kd"], "ks": TRUTH["ks"]} if hold_albedos else {}
    for seed in range(first_seed, first_seed + n):
        data = data_synth.synthesize("beckmann", TRUTH, DESIGN, data_synth.Noise(relative=0.03), seed=seed)
        post = posterior(data, "beckmann", priors=priors, walkers=walkers, steps=steps, progress=False, seed=seed)
        low68, high68 = post.interval("sigma", 0.68)
        low95, high95 = post.interval("sigma", 0.95)
        hits68.append(low68 <= TRUTH["sigma"] <= high68)
        hits95.append(low95 <= TRUTH["sigma"] <= high95)
    return np.mean(hits68), np.mean(hits95)


@pytest.mark.slow
def test_calibration_fast():
    n = 30
    c68, c95 = _coverage(n, 100, hold_albedos=True)
    assert abs(c68 - 0.68) <= 3 * np.sqrt(0.68 * 0.32 / n), c68
    assert abs(c95 - 0.95) <= 3 * np.sqrt(0.95 * 0.05 / n), c95


@pytest.mark.slow
def test_calibration_over_400_datasets():
    c68, c95 = _coverage(400, 2000, hold_albedos=True, walkers=8, steps=2000)
    assert abs(c68 - 0.68) <= 0.06, c68
    assert abs(c95 - 0.95) <= 0.04, c95


@pytest.mark.slow
def test_calibration_with_every_parameter_sampled():
    c68, c95 = _coverage(200, 7000, hold_albedos=False, walkers=16, steps=2000)
    assert abs(c68 - 0.68) <= 0.06, c68
    assert abs(c95 - 0.95) <= 0.04, c95
