"""Which devices brdffit's batched work runs on: every device JAX sees.

On a GPU machine that is the GPUs.  On a CPU, JAX shows one device that runs
a computation on one core; ``use_cpu_cores`` splits the CPU into one JAX
device per core (JAX's ``jax_num_cpu_devices``), so that work sharded over
devices — ``brdffit.fit_batch`` over problems, ``brdffit.posterior``
over walkers — runs on every core.  It has to happen before JAX runs its
first operation; the ``brdffit`` command line does it at start-up
(``BRDFFIT_CPU_DEVICES=1`` turns it off), a script calls it first thing.
"""

from __future__ import annotations

import os
import sys
import threading
from contextlib import contextmanager
from typing import TYPE_CHECKING

from ._compat import jax_backends_started

if TYPE_CHECKING:
    import jax


def cpu_cores() -> int:
    """The cores this process may run on (its affinity mask where the OS has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def use_cpu_cores(count: int | None = None) -> int:
    """Show the CPU to JAX as ``count`` devices (default: one per core); return the CPU device count.

    A no-op, returning the current count, once JAX has started its backends
    (the split cannot change then) or when the user set
    ``--xla_force_host_platform_device_count`` in ``XLA_FLAGS``.
    """
    import jax

    count = _checked(count)
    if not jax_backends_started() and "device_count" not in os.environ.get("XLA_FLAGS", ""):
        jax.config.update("jax_num_cpu_devices", count)
    return len(jax.devices("cpu"))


def request_cpu_cores(count: int | None = None) -> None:
    """``use_cpu_cores`` for a process that may never import JAX (the command line).

    Before JAX is imported this sets ``JAX_NUM_CPU_DEVICES``, the environment
    form of ``jax_num_cpu_devices`` that JAX reads when it is imported, so a
    command that needs no JAX does not import it; afterwards it is
    ``use_cpu_cores``.  A value the user set in the environment is kept.
    """
    count = _checked(count)
    if "jax" in sys.modules:
        use_cpu_cores(count)
    elif "device_count" not in os.environ.get("XLA_FLAGS", ""):
        os.environ.setdefault("JAX_NUM_CPU_DEVICES", str(count))


def _checked(count: int | None) -> int:
    count = cpu_cores() if count is None else int(count)
    if count < 1:
        raise ValueError(f"the CPU device count must be ≥ 1, not {count}")
    return count


def mesh(axis: str) -> jax.sharding.Mesh | None:
    """A one-dimensional mesh named ``axis`` over every device of the default backend; ``None`` for one device."""
    import jax
    import numpy as np

    devices = jax.devices()
    return None if len(devices) == 1 else jax.sharding.Mesh(np.array(devices), (axis,))


def _threads() -> list[int]:
    """The ids of this process's threads (Linux's /proc); empty elsewhere."""
    try:
        return [int(tid) for tid in os.listdir("/proc/self/task")]
    except OSError:
        return []


def _current_core() -> int | None:
    """The core the calling thread is running on now (field 39 of Linux's /proc/thread-self/stat)."""
    try:
        with open("/proc/thread-self/stat") as stream:
            fields = stream.read().rsplit(")", 1)[1].split()
        return int(fields[36])  # fields[0] is field 3 (the state)
    except (OSError, IndexError, ValueError):
        return None


# one_core may be entered by several threads at once: the outermost entry saves and restores
_PINNING = threading.Lock()
_pinned = {"depth": 0, "saved": {}, "process": None}

# calls of at most this many (walker, value) pairs run faster on one core (see one_core)
ONE_CORE_UP_TO = 400_000


@contextmanager
def one_core(enabled: bool = True):
    """Run every thread of this process on one core (the caller's current one) while the block runs.

    For short calls made one after another, as emcee's steps are, XLA
    splits each large fused loop over its CPU thread pool and runs the call
    on a dispatch thread; waking those threads costs more than the split
    saves, and they compete with the caller's own Python.  The same chain
    comes out either way.  The gain shrinks as calls grow and turns into a
    loss for large ones, so ``brdffit.posterior`` pins only calls of up
    to ``ONE_CORE_UP_TO`` (walker, value) pairs; ``BRDFFIT_ONE_CORE=0`` turns
    it off.  ``benchmarks/bench_posterior.py`` measures it (the performance
    page; the threshold's measurements are in ``CHANGELOG.md``, 0.1.0).

    Nested or concurrent entries share one pinning; the outermost restores
    every thread's affinity, and gives threads started meanwhile the
    process's original one.  It does nothing when ``enabled`` is false, off
    Linux, on a GPU backend, or where the affinity cannot be set.
    """
    import jax

    if (
        not enabled
        or os.environ.get("BRDFFIT_ONE_CORE", "").strip() == "0"
        or jax.default_backend() != "cpu"
        or not hasattr(os, "sched_setaffinity")
    ):
        yield
        return
    with _PINNING:
        _pinned["depth"] += 1
        if _pinned["depth"] == 1:
            _pin_every_thread()
    try:
        yield
    finally:
        with _PINNING:
            _pinned["depth"] -= 1
            if _pinned["depth"] == 0:
                _restore_every_thread()


def _pin_every_thread() -> None:
    saved = _pinned["saved"] = {}
    try:
        caller = os.sched_getaffinity(threading.get_native_id())
    except OSError:
        return
    _pinned["process"] = caller
    current = _current_core()
    core = {current if current in caller else min(caller)}
    for tid in _threads():
        try:
            mask = os.sched_getaffinity(tid)
            os.sched_setaffinity(tid, core)
        except OSError:  # that thread ended meanwhile, or may not be moved
            continue
        saved[tid] = mask


def _restore_every_thread() -> None:
    saved, process = _pinned["saved"], _pinned["process"]
    if process is None:
        return
    for tid in _threads():
        try:
            os.sched_setaffinity(tid, saved.get(tid, process))
        except OSError:
            pass
    _pinned["saved"], _pinned["process"] = {}, None
