"""The CLI's cache of exported solvers: same results as tracing, one module per function and shape."""

from __future__ import annotations

import numpy as np
import pytest

import brdffit
import data_synth
from brdffit import _caches as _export_cache


@pytest.fixture
def measurements():
    design = data_synth.make_design("random", n=300, distribution="cosine", seed=3).limited(theta_max=85.0)
    return data_synth.synthesize(
        "beckmann", {"kd": 0.1, "ks": 0.5, "sigma": 0.2}, design, data_synth.Noise(relative=0.01), seed=4
    )


def test_exported_solver_gives_the_traced_result(measurements, tmp_path):
    plain = brdffit.fit(measurements, "beckmann")
    _export_cache.enable(tmp_path)
    try:
        first = brdffit.fit(measurements, "beckmann")  # exports and stores
        stored = sorted(p.name for p in tmp_path.iterdir())
        second = brdffit.fit(measurements, "beckmann")  # loads the stored modules
        assert sorted(p.name for p in tmp_path.iterdir()) == stored
        brdffit.fit(measurements, "ggx")  # another model: its own modules
        assert len(list(tmp_path.iterdir())) > len(stored)
    finally:
        _export_cache.enable(None)
    assert len(stored) == 1  # the screening solve, which also returns the covariance Jacobian
    for result in (first, second):
        for name in plain.values:
            assert result.values[name] == pytest.approx(plain.values[name], rel=1e-12)
            assert result.stderr[name] == pytest.approx(plain.stderr[name], rel=1e-10)


def test_a_broken_module_falls_back_to_tracing(measurements, tmp_path):
    _export_cache.enable(tmp_path)
    try:
        brdffit.fit(measurements, "beckmann")
        for path in tmp_path.iterdir():
            path.write_bytes(b"not a module")
        result = brdffit.fit(measurements, "beckmann")
    finally:
        _export_cache.enable(None)
    assert result.converged and np.isfinite(result.values["sigma"])
