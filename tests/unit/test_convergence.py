"""MINUIT's EDM test: its formula against a closed form, and one rule for ``brdffit.fit`` and ``fit_batch``."""

from __future__ import annotations

import numpy as np
import pytest

import brdffit
import data_synth
from brdffit.batch import CONVERGED
from brdffit.fitting import (
    EDM_TOLERANCE,
    STEP_LIMITS,
    edm_from_jacobian,
    edm_from_normal_equations,
    step_limit_indices,
    within_edm_tolerance,
)
from brdffit.fitting._solver import status_name


def _linear_problem(seed: int, n: int = 40, p: int = 3):
    """y = A x + noise; the least-squares solution x̂ and a point x0 away from it."""
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(n, p))
    y = a @ rng.normal(size=p) + 0.1 * rng.normal(size=n)
    x_hat = np.linalg.solve(a.T @ a, a.T @ y)
    x0 = x_hat + rng.normal(scale=0.3, size=p)
    return a, y, x_hat, x0


def test_edm_of_a_linear_problem_is_the_chi2_one_gauss_newton_step_gains():
    """For r(x) = A x − y the Gauss–Newton step lands on x̂: EDM = (x0 − x̂)ᵀ AᵀA (x0 − x̂) = χ²(x0) − χ²(x̂)."""
    for seed in range(3):
        a, y, x_hat, x0 = _linear_problem(seed)
        r = a @ x0 - y
        closed_form = (x0 - x_hat) @ (a.T @ a) @ (x0 - x_hat)
        gain = np.sum(r**2) - np.sum((a @ x_hat - y) ** 2)
        assert closed_form == pytest.approx(gain, rel=1e-9)
        assert edm_from_jacobian(a, r, 1.0) == pytest.approx(closed_form, rel=1e-10)
        assert edm_from_jacobian(a, r, 2.5) == pytest.approx(closed_form / 2.5, rel=1e-10)
        # at the minimum nothing is left to gain
        assert edm_from_jacobian(a, a @ x_hat - y, 1.0) < 1e-20


def test_the_batch_edm_from_normal_equations_equals_the_single_one():
    problems = [_linear_problem(seed) for seed in range(4)]
    jac = np.stack([a for a, *_ in problems])
    r = np.stack([a @ x0 - y for a, y, _, x0 in problems])
    scale = np.array([1.0, 2.0, 0.5, 3.0])
    gram, gradient = np.einsum("bni,bnj->bij", jac, jac), np.einsum("bni,bn->bi", jac, r)
    batch = edm_from_normal_equations(gram, gradient, scale)
    single = [edm_from_jacobian(j, v, s) for j, v, s in zip(jac, r, scale)]
    np.testing.assert_allclose(batch, single, rtol=1e-9)


def test_a_column_repeated_adds_no_distance():
    """J with a column twice (a direction the data do not determine): both forms give r's projection on J's columns."""
    a, y, _, x0 = _linear_problem(5)
    r = a @ x0 - y
    repeated = np.concatenate([a, a[:, :1]], axis=1)
    expected = edm_from_jacobian(a, r, 1.0)
    assert edm_from_jacobian(repeated, r, 1.0) == pytest.approx(expected, rel=1e-9)
    gram, gradient = (repeated.T @ repeated)[None], (repeated.T @ r)[None]
    assert edm_from_normal_equations(gram, gradient, np.ones(1))[0] == pytest.approx(expected, rel=1e-7)


def test_the_decision_and_the_step_limits():
    assert within_edm_tolerance(EDM_TOLERANCE / 2) and not within_edm_tolerance(EDM_TOLERANCE)
    np.testing.assert_array_equal(within_edm_tolerance(np.array([0.0, 1e-3])), [True, False])
    assert sorted(status_name(i) for i in step_limit_indices()) == sorted(STEP_LIMITS)


def test_a_mixture_stopped_at_its_step_limit_is_converged_alone_and_in_a_batch():
    """The demo's data (two Beckmann lobes) fitted with ggx+ggx creep along a flat valley: at a 100-step
    limit the single fit is converged by EDM, and so is the batch from the same start with the same limit."""
    from brdffit import demo

    design = data_synth.make_design("hemisphere", **demo.DESIGN)
    data = data_synth.synthesize(demo.TRUTH_MODEL, demo.TRUTH, design, data_synth.Noise(**demo.NOISE), seed=1)
    single = brdffit.fit(data, "ggx+ggx", max_steps=100)  # raises if not converged
    s = single.statistics
    assert s["status"] == "converged_by_edm" and s["steps"] == 100 and s["edm"] < EDM_TOLERANCE

    names = single.model.param_names
    starts = np.array([[single.init[name] for name in names]] * 2)
    batch = brdffit.fit_batch(
        [data, data], "ggx+ggx", starts=starts, max_steps=100, retry_steps=100, rtol=1e-10, atol=1e-12
    )
    assert list(batch.status) == [CONVERGED, CONVERGED] and list(batch.steps) == [100, 100]
    assert batch.statistics["converged_by_edm"] == 2 and batch.statistics["retried"] == 0
    assert batch.status_counts()["converged"] == 2 and batch.converged.all()
    np.testing.assert_allclose(batch.chi2, s["chi2"], rtol=1e-8)
    for k, name in enumerate(names):
        assert abs(batch.values[0, k] - single.values[name]) < 0.02 * single.stderr[name], name


def test_a_checkpoint_block_saved_before_the_count_existed_counts_none(tmp_path):
    """``fit_in_blocks`` adds ``converged_by_edm`` over blocks; a block file without it (an earlier brdffit) reads 0."""
    from brdffit.batch._blocks import FIELDS, BlockCheckpoint

    checkpoint = BlockCheckpoint(tmp_path / "run", {"model": "beckmann"}, resume=False)
    arrays = {name: np.zeros(3) for name in FIELDS}
    checkpoint.save(0, {**arrays, "retried": np.asarray(2)})
    loaded = checkpoint.load(0)
    assert int(loaded["retried"]) == 2 and int(loaded["converged_by_edm"]) == 0
    checkpoint.save(1, {**arrays, "retried": np.asarray(0), "converged_by_edm": np.asarray(5)})
    assert int(checkpoint.load(1)["converged_by_edm"]) == 5
    checkpoint.save(2, arrays)  # without "retried" the file is damaged, as before
    with pytest.raises(ValueError, match="damaged block file"):
        checkpoint.load(2)
