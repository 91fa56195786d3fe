"""Every read of a dependency's private names, in one place.

Nothing else in brdffit reads a private attribute of another package.  Each
function here says what it reads and why there is no public way;
``tests/unit/test_compat.py`` fails loudly when a dependency changes them.

* optimistix's ``RESULTS`` is an ``equinox.Enumeration``: it has no public
  way to turn a result into an integer (which a ``vmap``-ed solve must return,
  since enumeration items are not arrays) nor to list its names and messages.
* optimistix's solution state (``_GaussNewtonState`` of a least-squares
  solve, ``_TrustRegionState`` of its search) has no public accessors: the
  Jacobian the solve ends with, and the trust region's step size, are read
  from their fields.
* JAX has no public way to ask whether its backends have started (after
  that, the CPU device count can no longer change).
* JAX's compilation cache has no public way to mark an entry as used: its
  eviction (``jax/_src/lru_cache.py``) reads a ``KEY-atime`` file beside
  every ``KEY-cache`` entry.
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


def final_jacobian(solution):
    """The Jacobian ∂r/∂y at the end of an ``optimistix.least_squares`` solve, as a lineax operator.

    A Gauss–Newton-type solver (``LevenbergMarquardt``) keeps it, at the last accepted point (the
    solution), in its state: ``solution.state.f_info.jac`` (``optimistix._solver.gauss_newton._GaussNewtonState``).
    """
    return solution.state.f_info.jac


def trust_region_step_size(state):
    """The step size of a trust-region search's state (``optimistix._solver.trust_region._TrustRegionState``)."""
    return state.step_size


def with_trust_region_step_size(state, step_size):
    """A copy of a trust-region search's state with its step size replaced."""
    import equinox as eqx

    return eqx.tree_at(lambda s: s.step_size, state, step_size)


def jax_backends_started() -> bool:
    """Whether JAX has initialised its backends (``jax._src.xla_bridge.backends_are_initialized``)."""
    from jax._src import xla_bridge

    return bool(xla_bridge.backends_are_initialized())


def run_exit_handlers() -> None:
    """Run (and clear) the functions registered with ``atexit``, as exit would (``atexit._run_exitfuncs``)."""
    import atexit

    atexit._run_exitfuncs()


def adopt_jax_cache_entries(directory) -> None:
    """Give every entry of JAX's compilation cache in ``directory`` that has none the last-use file its eviction reads.

    JAX's ``LRUCache`` stores a program as ``KEY-cache`` and its last use as ``KEY-atime`` (8 bytes,
    little-endian nanoseconds), and its eviction reads the ``-atime`` file of every entry; only a
    process that evicts writes them, so an entry written by one that does not (a script that
    pointed JAX at the folder with no size limit) would make the next eviction fail.  An adopted
    entry counts as used when it was written.  Done under JAX's lock file (``.lockfile``), as its
    eviction is; an unreadable folder or a busy lock leaves the folder as it is.
    """
    from pathlib import Path

    directory = Path(directory)
    try:
        import filelock

        entries = [
            p for p in directory.glob("*-cache") if not p.with_name(p.name[: -len("-cache")] + "-atime").exists()
        ]
        if not entries:
            return
        with filelock.FileLock(directory / ".lockfile", timeout=10):
            for entry in entries:
                atime = entry.with_name(entry.name[: -len("-cache")] + "-atime")
                if entry.exists() and not atime.exists():
                    atime.write_bytes(entry.stat().st_mtime_ns.to_bytes(8, "little"))
    except Exception:  # noqa: BLE001 — an unreadable folder or a busy lock: JAX's own handling applies
        return
