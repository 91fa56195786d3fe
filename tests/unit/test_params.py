"""The near-a-bound rule of ``brdffit.params``: the margins its comment states, per transform."""

from __future__ import annotations

import math

import numpy as np
import pytest

from brdffit.params import BOUND_U, near_bound, to_unbounded

MARGIN = math.exp(-BOUND_U)  # 1.2e-4


@pytest.mark.parametrize(
    ("kind", "lower", "upper", "near", "inside"),
    [
        ("log", 0.0, math.inf, 0.9 * MARGIN, 1.1 * MARGIN),
        ("shifted_log", 0.5, math.inf, 0.5 + 0.9 * MARGIN, 0.5 + 1.1 * MARGIN),
        ("logit", 0.0, 1.0, 0.9 * MARGIN, 1.1 * MARGIN),
        # over [0, 10⁶] the margin is set in p, not in u: n = 123 (u ≈ −9) is inside
        ("logit", 0.0, 1e6, 0.9 * MARGIN, 123.0),
        ("log_logit", 1e-3, 2.0, 1e-3 * (1 + 0.9 * MARGIN * math.log(2e3)), 1e-3 * (1 + 1.1 * MARGIN * math.log(2e3))),
    ],
)
def test_the_lower_margin_of_each_transform(kind, lower, upper, near, inside):
    u = [to_unbounded(kind, p, lower, upper, margin=0.0) for p in (near, inside)]
    np.testing.assert_array_equal(near_bound(kind, u, lower, upper), [-1, 0])


@pytest.mark.parametrize(
    ("kind", "lower", "upper"), [("logit", 0.0, 1.0), ("logit", 0.0, 1e6), ("log_logit", 1e-3, 2.0)]
)
def test_the_upper_margin_is_the_same_fraction(kind, lower, upper):
    scale = (upper - lower) if kind == "logit" else upper * math.log(upper / lower)
    u = [to_unbounded(kind, upper - f * MARGIN * scale, lower, upper, margin=0.0) for f in (0.9, 1.1)]
    np.testing.assert_array_equal(near_bound(kind, u, lower, upper), [1, 0])


def test_an_unbounded_parameter_is_never_near_a_bound():
    assert not np.any(near_bound("identity", [-1e6, 0.0, 1e6], -math.inf, math.inf))
