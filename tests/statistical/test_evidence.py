"""Model evidence by PSIS-LOO (``brdffit/sampling/_evidence.py``).

- The pointwise likelihood against scipy.stats' densities of the same data,
  for each likelihood (with stderr, and with the sampled noise scale).
- The stacking weights against ArviZ's where ArviZ's are well-posed, and
  against finite differences of their objective.
- The ranking (issue #16's test; slow, and on short chains by the CLI in
  ``tests/integration/test_evidence_cli.py``): on data from a two-lobe truth the two-lobe
  model wins by more than 4 standard errors of the difference; on one-lobe data
  the extra lobe is not preferred by more than 2; and the true model's p_loo is
  its number of parameters (Vehtari et al. 2017, §2: p_loo ≈ k for a
  well-specified model under weak priors).
"""

from __future__ import annotations

import warnings
from dataclasses import replace

import numpy as np
import pytest
from scipy import stats

import brdffit
import data_synth
from brdffit.sampling import compare_posteriors, evidence, log_likelihood_draws, posterior
from brdffit.sampling._evidence import _draws, stacking_weights

DESIGN = data_synth.make_design("random", n=1000, distribution="cosine", seed=3).limited(theta_max=80.0)
SMALL = data_synth.make_design("random", n=120, distribution="cosine", seed=7).limited(theta_max=80.0)
TWO_LOBES = {"kd": 0.1, "ks": 0.8, "sigma_0": 0.08, "sigma_1": 0.35, "w_0": 0.4}


def _prediction(post, measurements, theta):
    params = {**post.fixed, **dict(zip(post.names, theta))}
    params.pop("ln_sigma", None)
    wi, wo = measurements.directions()
    return np.asarray(post.model.brdf(params, wi, wo)).reshape(len(measurements), -1)


@pytest.mark.parametrize("likelihood", ["gaussian", "student_t", "lognormal"])
def test_the_pointwise_likelihood_is_the_density_of_each_measurement(likelihood):
    m = data_synth.synthesize(
        "ggx", {"kd": 0.1, "ks": 0.5, "alpha": 0.3}, SMALL, data_synth.Noise(relative=0.03), seed=2
    )
    if likelihood == "lognormal":  # without stderr: the noise scale is sampled
        m = brdffit.Measurements(m.theta_i, m.phi_i, m.theta_o, m.phi_o, m.values)
    post = posterior(m, "ggx", likelihood=likelihood, steps=40, walkers=8, progress=False, theta_max=70.0)
    values = log_likelihood_draws(post, m, draws=24)
    theta = _draws(post, 24)
    assert values.shape == (*theta.shape[:2], int(post.mask.sum()))
    y = m.values.reshape(len(m), -1)[post.mask]
    for walker, step in [(0, 0), (3, 1), (7, 2)]:
        f = _prediction(post, m, theta[walker, step])[post.mask]
        if likelihood == "gaussian":
            expected = stats.norm.logpdf(y, f, m.stderr.reshape(len(m), -1)[post.mask])
        elif likelihood == "student_t":
            scale = m.stderr.reshape(len(m), -1)[post.mask]
            expected = stats.t.logpdf(y, 4.0, f, scale)
        else:  # ln(ε + y) ~ N(ln(ε + f), s), ε = 1e-9 of the peak (the log loss's): the density of ln(ε + y)
            s = np.exp(theta[walker, step][post.names.index("ln_sigma")])
            epsilon = 1e-9 * np.abs(m.values[post.mask]).max()
            expected = stats.norm.logpdf(np.log(epsilon + y), np.log(epsilon + f), s)
        np.testing.assert_allclose(values[walker, step], expected.sum(axis=1), rtol=1e-10, atol=1e-10)


def test_stacking_weights_match_arviz_where_it_is_well_posed_and_ignore_a_shared_shift():
    import arviz as az

    rng = np.random.default_rng(4)
    pointwise = np.stack([rng.normal(-1.0, 0.3, 200), rng.normal(-1.02, 0.3, 200), rng.normal(-1.3, 0.5, 200)])
    ours = stacking_weights(pointwise)
    names = ["a", "b", "c"]
    data = {
        name: az.from_dict(
            posterior={"x": rng.normal(size=(2, 50))},
            log_likelihood={"y": np.broadcast_to(row, (2, 50, row.size)) + 1e-9 * rng.normal(size=(2, 50, row.size))},
        )
        for name, row in zip(names, pointwise)
    }
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # ArviZ's notices on draws this alike
        theirs = az.compare(data, ic="loo", method="stacking")["weight"]
    np.testing.assert_allclose(ours, [theirs[n] for n in names], atol=2e-3)
    assert ours.sum() == pytest.approx(1.0)

    # a shift of every model at one observation (an outlier) does not change them: ArviZ's do change
    shifted = pointwise.copy()
    shifted[:, 0] -= 1e5
    np.testing.assert_allclose(stacking_weights(shifted), ours, atol=1e-6)


def test_evidence_refuses_posteriors_that_are_not_comparable():
    m = data_synth.synthesize("beckmann", {"kd": 0.1, "ks": 0.8, "sigma": 0.2}, SMALL, data_synth.Noise(relative=0.03))
    a = posterior(m, "beckmann", steps=20, walkers=8, progress=False)
    with pytest.raises(ValueError, match="different likelihoods"):
        evidence({"a": a, "b": replace(a, likelihood="student_t")}, m)
    with pytest.raises(ValueError, match="different samples"):
        evidence({"a": a, "c": replace(a, mask=m.theta_i < 60.0)}, m)
    with pytest.raises(ValueError, match="sampled from"):
        log_likelihood_draws(a, m.select(np.arange(len(m)) < 50))


@pytest.fixture(scope="module")
def two_lobe_evidence():
    m = data_synth.synthesize("beckmann+beckmann", TWO_LOBES, DESIGN, data_synth.Noise(relative=0.03), seed=5)
    return compare_posteriors(m, ["beckmann", "beckmann+beckmann"], steps=800, walkers=24, seed=1)


@pytest.mark.slow  # the ranking on short chains: tests/integration/test_evidence_cli.py
def test_two_lobe_data_prefer_the_two_lobe_model_by_more_than_four_standard_errors(two_lobe_evidence):
    rows = two_lobe_evidence.rows
    assert rows[0]["model"] == "beckmann+beckmann"
    assert rows[1]["elpd_diff"] > 4 * rows[1]["dse"], rows
    assert rows[0]["weight"] > 0.95
    assert "clearly preferred over beckmann" in two_lobe_evidence.verdict()
    assert abs(rows[0]["p_loo"] - 5) < 1.5, rows[0]  # kd, ks, σ0, σ1, w0
    assert rows[0]["pareto_k_max"] < rows[0]["k_threshold"]


@pytest.mark.slow  # the ranking on short chains: tests/integration/test_evidence_cli.py
def test_one_lobe_data_do_not_prefer_an_extra_lobe_beyond_two_standard_errors():
    m = data_synth.synthesize(
        "beckmann", {"kd": 0.1, "ks": 0.8, "sigma": 0.2}, DESIGN, data_synth.Noise(relative=0.03), seed=5
    )
    ranked = compare_posteriors(m, ["beckmann", "beckmann+beckmann"], steps=800, walkers=24, seed=1)
    one = next(row for row in ranked.rows if row["model"] == "beckmann")
    two = next(row for row in ranked.rows if row["model"] == "beckmann+beckmann")
    if ranked.rows[0]["model"] == "beckmann+beckmann":
        assert one["elpd_diff"] < 2 * one["dse"], ranked.rows
    assert "not distinguishable" in ranked.verdict() or ranked.rows[0]["model"] == "beckmann"
    assert abs(one["p_loo"] - 3) < 1.5, one  # kd, ks, σ
    assert two["p_loo"] < one["p_loo"] + 2.5  # the extra lobe buys little flexibility the data use
