"""Every read of a dependency's private names, in one place.

Nothing else in brdffit reads a private attribute of another package.  Each
function here says what it reads and why there is no public way;
``tests/unit/test_compat.py`` fails loudly when a dependency changes them.

* optimistix's ``RESULTS`` is an ``equinox.Enumeration``: it has no public
  way to turn a result into an integer (which a ``vmap``-ed solve must return,
  since enumeration items are not arrays) nor to list its names and messages.
* JAX has no public way to ask whether its backends have started (after
  that, the CPU device count can no longer change).
* Python's ``atexit`` has no public way to run its handlers early: the CLI
  runs them itself before it leaves with ``os._exit``, which skips tearing
  down XLA's CPU client (``brdffit.cli.console``).
"""

from __future__ import annotations


def result_index(result):
    """The integer index of an ``optimistix.RESULTS`` item (a traced array inside jit)."""
    return result._value


def result_names() -> tuple[str, ...]:
    """The names of ``optimistix.RESULTS`` in index order (``"successful"`` first)."""
    import optimistix as optx

    return tuple(optx.RESULTS._name_to_item)


def result_messages() -> tuple[str, ...]:
    """optimistix's human message for each ``RESULTS`` index ('' for success)."""
    import optimistix as optx

    return tuple(optx.RESULTS._index_to_message)


def jax_backends_started() -> bool:
    """Whether JAX has initialised its backends (``jax._src.xla_bridge.backends_are_initialized``)."""
    from jax._src import xla_bridge

    return bool(xla_bridge.backends_are_initialized())


def run_exit_handlers() -> None:
    """Run (and clear) the functions registered with ``atexit``, as exit would (``atexit._run_exitfuncs``)."""
    import atexit

    atexit._run_exitfuncs()
