"""The adapter over dependencies' private names (brdffit/_compat.py): fails loudly when a dependency changes them."""

from __future__ import annotations

import subprocess
import sys

import jax
import jax.numpy as jnp
import lineax as lx
import numpy as np
import optimistix as optx

from brdffit import _compat
from brdffit.fitting._solver import status_message, status_name


def test_optimistix_result_names_and_messages_line_up():
    names = _compat.result_names()
    messages = _compat.result_messages()
    assert names[0] == "successful" and "max_steps_reached" in names
    assert len(messages) == len(names) and messages[0] == ""
    assert all(isinstance(m, str) and m for m in messages[1:])


def test_result_index_is_the_position_of_the_name():
    names = _compat.result_names()
    for name in ("successful", "max_steps_reached", "nonlinear_max_steps_reached"):
        if name in names:
            index = int(_compat.result_index(getattr(optx.RESULTS, name)))
            assert names[index] == name == status_name(index)


def test_result_index_inside_jit_from_a_real_solve():
    def residuals(x, args):
        return x - args

    def solve(target):
        solution = optx.least_squares(
            residuals,
            optx.LevenbergMarquardt(rtol=1e-8, atol=1e-8),
            jnp.zeros(2),
            args=target,
            max_steps=1,
            throw=False,
        )
        return _compat.result_index(solution.result)

    index = int(jax.jit(solve)(jnp.array([3.0, -2.0])))
    assert _compat.result_names()[index] != "successful"  # one step cannot converge
    assert status_message(index)  # and it has a message


def test_final_jacobian_is_the_jacobian_at_the_solution():
    """What ``brdffit.fit_batch``'s standard errors read: ∂r/∂y at ``solution.value``, from a real LM solve."""

    def residuals(y, args):
        return jnp.stack([y[0] - 3.0, 2.0 * (y[1] + 2.0), 0.5 * y[0] * y[1] - args])

    solver = optx.LevenbergMarquardt(rtol=1e-12, atol=1e-12)
    solution = optx.least_squares(residuals, solver, jnp.array([1.0, 1.0]), args=1.0, max_steps=200, throw=False)
    assert _compat.result_names()[int(_compat.result_index(solution.result))] == "successful"
    held = lx.materialise(_compat.final_jacobian(solution)).as_matrix()
    fresh = jax.jacfwd(residuals)(solution.value, 1.0)
    np.testing.assert_allclose(held, fresh, rtol=1e-10, atol=1e-12)


def test_trust_region_step_size_reads_and_replaces_the_search_state():
    search = optx.ClassicalTrustRegion()
    state = search.init(jnp.zeros(2), None)
    assert float(_compat.trust_region_step_size(state)) > 0
    replaced = _compat.with_trust_region_step_size(state, jnp.array(0.25))
    assert type(replaced) is type(state)
    assert float(_compat.trust_region_step_size(replaced)) == 0.25
    assert float(_compat.trust_region_step_size(state)) != 0.25  # a copy: the state itself is unchanged


def test_adopted_cache_entries_let_jax_evict(tmp_path):
    """An entry written with no size limit has no ``-atime`` file; adopted, JAX's own eviction can drop it."""
    from jax._src.lru_cache import LRUCache  # the class behind jax_compilation_cache_dir

    LRUCache(str(tmp_path), max_size=-1).put("old", b"x" * 100)  # no limit: no -atime file
    assert (tmp_path / "old-cache").exists() and not (tmp_path / "old-atime").exists()
    _compat.adopt_jax_cache_entries(tmp_path)
    atime = (tmp_path / "old-atime").read_bytes()
    assert int.from_bytes(atime, "little") == (tmp_path / "old-cache").stat().st_mtime_ns
    LRUCache(str(tmp_path), max_size=150).put("new", b"y" * 100)  # evicts "old", reading its -atime
    assert not (tmp_path / "old-cache").exists() and (tmp_path / "new-cache").exists()


def test_jax_backends_started_after_a_computation():
    jnp.zeros(1).block_until_ready()
    assert _compat.jax_backends_started() is True


def test_run_exit_handlers_runs_atexit_handlers_once():
    """In a process of its own: the handlers run, in atexit's order, and are not run again at exit."""
    code = (
        "import atexit, os, sys\n"
        "from brdffit._compat import run_exit_handlers\n"
        "atexit.register(print, 'second')\n"
        "atexit.register(print, 'first')\n"
        "run_exit_handlers()\n"
        "print('after', flush=True)\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True)
    assert run.stdout.split() == ["first", "second", "after"]
