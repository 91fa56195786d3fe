"""Standard errors are honest: ±1 stderr covers the truth in 68 % of datasets.

Each dataset is a fresh noise draw (its own seed) of one truth on one
design; the fit's stderr (JᵀJ at the optimum) is compared with the actual
error.  For N datasets the coverage fraction has a binomial sd of
sqrt(0.68·0.32/N).

- Slow (N = 400): the χ² fit with stderr, and two fits without stderr whose
  covariance is scaled by the reduced χ² (absolute residuals on additive
  noise, log residuals on log-normal noise).  Each parameter must cover
  68 % ± 6 %: the issue's band, 2.6 sd at N = 400, so a correct estimator
  fails it about 1 % of the time.
- Fast (N = 40, χ² only): the 1σ fraction within 68 % ± 3 sd and the 2σ
  fraction (95.4 %) ≥ 82 %.
- Batched, slow (2,000 problems, one ``fit_batch``): each parameter's 1σ fraction
  within 68 % ± 3 sd (measured at 4,000 problems: 68.4–68.7 %).

The ``relative`` loss is left out on purpose: dividing by the noisy y
biases it by ~σ² per sample, and at 3 % noise its 1σ coverage of kd falls
to ~57 % (measured); the README says to prefer ``log`` for relative noise.
"""

import numpy as np
import pytest

import brdffit
import data_synth

DESIGN = data_synth.make_design("in_plane", theta_i=[10, 30, 50, 70], step=3.0, theta_max=80.0, retro_hole=3.0)
TRUTH = {"kd": 0.15, "ks": 0.6, "sigma": 0.25}


NOISE = {
    "chi2": data_synth.Noise(relative=0.03),
    "log": data_synth.Noise(relative=0.03),
    "absolute": data_synth.Noise(gaussian=0.01),
}


def _coverage(n_datasets, loss, first_seed=1000):
    within_1, within_2 = [], []
    for seed in range(first_seed, first_seed + n_datasets):
        data = data_synth.synthesize("beckmann", TRUTH, DESIGN, NOISE[loss], seed=seed)
        if loss != "chi2":  # no stderr: the covariance is scaled by the reduced χ²
            data = brdffit.Measurements(data.theta_i, data.phi_i, data.theta_o, data.phi_o, data.values)
        result = brdffit.fit(data, "beckmann", loss=loss, multistart=3)
        z = np.array([(result.values[k] - v) / result.stderr[k] for k, v in TRUTH.items()])
        within_1.append(np.abs(z) <= 1)
        within_2.append(np.abs(z) <= 2)
    return np.mean(within_1, axis=0), np.mean(within_2, axis=0)


def test_coverage_fast():
    one, two = _coverage(40, "chi2")
    sd = np.sqrt(0.68 * 0.32 / 40)
    assert np.all(np.abs(one - 0.68) < 3 * sd), one
    assert np.all(two >= 0.82), two


@pytest.mark.slow
@pytest.mark.parametrize("loss", ["chi2", "absolute", "log"])
def test_coverage_over_400_datasets(loss):
    one, _ = _coverage(400, loss, first_seed=5000)
    assert np.all(np.abs(one - 0.68) <= 0.06), one


@pytest.mark.slow  # fit_batch's stderr equals the single fit's: tests/unit/test_batch.py
def test_batch_coverage_over_2000_problems():
    """fit_batch's stderr (from the Jacobian LM holds at its solution): ±1 stderr covers 68 % ± 3 sd.

    2,000 problems of 64 random directions each, truths drawn over the
    ranges of ``benchmarks/bench_batch.py``, 1 % relative noise, χ².
    """
    rng = np.random.default_rng(11)
    n, samples = 2000, 64
    design = data_synth.make_design("random", n=samples + 16, distribution="cosine", seed=3).limited(theta_max=85.0)
    keep = slice(0, samples)
    angles = [np.asarray(a)[keep] for a in (design.theta_i, design.phi_i, design.theta_o, design.phi_o)]
    truth = np.stack([rng.uniform(0.05, 0.5, n), rng.uniform(0.2, 1.0, n), rng.uniform(0.08, 0.5, n)], axis=1)
    clean = np.stack([brdffit.evaluate("beckmann", {"kd": kd, "ks": ks, "sigma": s}, *angles) for kd, ks, s in truth])
    stderr = 0.01 * clean + 1e-6
    values = clean + stderr * rng.standard_normal(clean.shape)
    wi, wo = brdffit.geometry.directions_from_degrees(*angles)
    problems = brdffit.problems_from_arrays(
        np.broadcast_to(np.asarray(wi), (n, samples, 3)),
        np.broadcast_to(np.asarray(wo), (n, samples, 3)),
        values,
        stderr=stderr,
    )
    result = brdffit.fit_batch(problems, "beckmann")
    sd = np.sqrt(0.68 * 0.32 / n)
    for k, name in enumerate(("kd", "ks", "sigma")):
        z = (result[name] - truth[:, k]) / result.error(name)
        assert np.all(np.isfinite(z)), name
        assert abs(np.mean(np.abs(z) <= 1) - 0.68) < 3 * sd, (name, np.mean(np.abs(z) <= 1))
