"""The adapter over dependencies' private names (brdffit/_compat.py): fails loudly when a dependency changes them."""

from __future__ import annotations

import subprocess
import sys

import jax
import jax.numpy as jnp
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
