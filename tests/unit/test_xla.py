"""brdffit's compiler options: accepted by this XLA, the same numbers, nested calls inlined."""

from __future__ import annotations

from functools import partial

import jax
import jax.numpy as jnp
import numpy as np

from brdffit import _xla


def test_the_cpu_options_are_accepted_here():
    assert jax.default_backend() == "cpu"
    assert _xla.cpu_compiler_options() == _xla.CPU_COMPILER_OPTIONS


def _program(scale, x):
    y = jnp.sin(x) * scale + jnp.cumsum(x**2)
    return jnp.linalg.solve(jnp.eye(x.size) + jnp.outer(y, y) * 1e-3, y)


def test_same_numbers_at_top_level_and_when_inlined(rng):
    x = jnp.asarray(rng.normal(size=64))
    ours = _xla.jit(_program, static_argnums=0)
    plain = jax.jit(_program, static_argnums=0)
    np.testing.assert_allclose(ours(2, x), plain(2, x), rtol=1e-13, atol=1e-15)
    # inside another program the function is inlined without options (XLA takes them only at the top)
    outer = jax.jit(lambda x: ours(2, x) + 1.0)
    np.testing.assert_allclose(outer(x), plain(2, x) + 1.0, rtol=1e-13, atol=1e-15)
    assert ours._top is not None and ours._nested is not None
    assert ours.__name__ == "_program"


def test_the_decorator_form():
    @partial(_xla.jit, static_argnums=1)
    def power(x, n):
        return x**n

    assert float(power(jnp.asarray(3.0), 2)) == 9.0


def test_brdffit_xla_defaults_turns_the_options_off(monkeypatch):
    monkeypatch.setenv("BRDFFIT_XLA_DEFAULTS", "1")
    assert _xla.cpu_compiler_options.__wrapped__() is None
    monkeypatch.setenv("BRDFFIT_XLA_DEFAULTS", "0")
    assert _xla.cpu_compiler_options.__wrapped__() == _xla.CPU_COMPILER_OPTIONS
