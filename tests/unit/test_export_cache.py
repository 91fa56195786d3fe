"""The CLI's cache of exported solvers: same results as tracing, one module per function and shape."""

from __future__ import annotations

import types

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
    # the screening solve (which also returns the covariance Jacobian), the starts' lobe values
    # (a brdffit._xla.jit program, stored on its own), and the fact that XLA takes brdffit's options
    assert len([p for p in stored if p.endswith(".jaxexport")]) == 2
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


TRACED = []  # the static argument of each trace of _scaled


def _scaled(model, x):
    import jax.numpy as jnp

    TRACED.append(model)
    return jnp.sin(x) * len(str(model))


def _program():
    """``_scaled`` jitted, as a new function object each time (JAX reuses no trace of its own)."""
    from brdffit import _xla

    return _xla.jit(types.FunctionType(_scaled.__code__, _scaled.__globals__, "_scaled"), static_argnums=0)


def test_a_jitted_function_is_loaded_not_traced_in_a_new_process(tmp_path):
    """A top-level call of a module-level ``brdffit._xla.jit`` program is stored once, then loaded untraced."""
    TRACED.clear()
    x = np.linspace(0.0, 1.0, 7)
    plain = np.asarray(_program()("beckmann", x))
    _export_cache.enable(tmp_path)
    try:
        first = np.asarray(_program()("beckmann", x))  # traced for export, stored
        assert len(TRACED) == 2 and len(list(tmp_path.glob("*.jaxexport"))) == 1
        _export_cache._LOADED.clear()  # as a new process would start
        fresh = _program()
        second = np.asarray(fresh("beckmann", x))  # loaded from the file
        third = np.asarray(fresh("beckmann", x))  # kept in memory
        assert len(TRACED) == 2
        unstable = np.asarray(fresh(object(), x))  # a repr with an address: traced, not stored
        assert len(TRACED) == 3 and len(list(tmp_path.glob("*.jaxexport"))) == 1
    finally:
        _export_cache.enable(None)
        _export_cache._LOADED.clear()
    np.testing.assert_array_equal(first, plain)
    np.testing.assert_array_equal(second, plain)
    np.testing.assert_array_equal(third, plain)
    assert unstable.shape == plain.shape


def test_a_closure_is_never_stored(tmp_path):
    """A closure may hold data its name and shapes do not describe: it is always traced."""
    from brdffit import _xla

    x = np.linspace(0.0, 1.0, 5)
    _export_cache.enable(tmp_path)
    try:
        for scale in (2.0, 3.0):
            closure = _xla.jit(lambda v, scale=scale: v * scale)  # noqa: B023 — bound by the default
            holding = _xla.jit((lambda s: lambda v: v * s)(scale))
            np.testing.assert_array_equal(np.asarray(holding(x)), x * scale)
            np.testing.assert_array_equal(np.asarray(closure(x)), x * scale)
    finally:
        _export_cache.enable(None)
    assert not list(tmp_path.glob("*.jaxexport"))
