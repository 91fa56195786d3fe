"""evaluate_draws (many parameter sets in one call) against evaluate, one set at a time."""

import numpy as np
import pytest

import brdffit
from brdffit._evaluate import evaluate_draws


@pytest.mark.parametrize("name, channels", [("beckmann+beckmann", 1), ("ggx", 3)])
def test_draws_equal_one_evaluation_each(name, channels, rng):
    model = brdffit.models.get(name, channels=channels)
    count = 7
    draws = {}
    for spec in model.param_specs:
        if spec.name.startswith("w_"):
            continue
        draws[spec.name] = spec.default * rng.uniform(0.5, 1.5, count)
    if model.is_mixture:
        draws["w_0"] = rng.uniform(0.1, 0.9, count)  # w_1 left out: 1 − w_0
    theta_o = np.linspace(0.0, 85.0, 18)
    got = evaluate_draws(model, draws, 30.0, 0.0, theta_o, 180.0)
    assert got.shape == (count, *np.shape(brdffit.evaluate(model, model.defaults(), 30.0, 0.0, theta_o, 180.0)))
    for k in range(count):
        one = {n: float(v[k]) for n, v in draws.items()}
        expected = brdffit.evaluate(model, one, 30.0, 0.0, theta_o, 180.0)
        np.testing.assert_allclose(got[k], expected, rtol=1e-13, atol=0)
