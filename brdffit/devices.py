"""Which devices brdffit's batched work runs on: every device JAX sees.

On a GPU machine that is the GPUs.  On a CPU, JAX shows one device that runs
a computation on one core; :func:`use_cpu_cores` splits the CPU into one JAX
device per core (JAX's ``jax_num_cpu_devices``), so that work sharded over
devices — :func:`brdffit.fit_batch` over problems, :func:`brdffit.posterior`
over walkers — runs on every core.  It has to happen before JAX runs its
first operation; the ``brdffit`` command line does it at start-up
(``BRDFFIT_CPU_DEVICES=1`` turns it off), a script calls it first thing.
"""

from __future__ import annotations

import os

import jax
import numpy as np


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
    count = cpu_cores() if count is None else int(count)
    if count < 1:
        raise ValueError(f"the CPU device count must be ≥ 1, not {count}")
    from jax._src import xla_bridge

    if not xla_bridge.backends_are_initialized() and "device_count" not in os.environ.get("XLA_FLAGS", ""):
        jax.config.update("jax_num_cpu_devices", count)
    return len(jax.devices("cpu"))


def mesh(axis: str) -> jax.sharding.Mesh | None:
    """A one-dimensional mesh named ``axis`` over every device of the default backend; ``None`` for one device."""
    devices = jax.devices()
    return None if len(devices) == 1 else jax.sharding.Mesh(np.array(devices), (axis,))
