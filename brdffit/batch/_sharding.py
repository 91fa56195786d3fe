"""Work split over devices: one program per device over the leading axis (``jax.shard_map``)."""

from __future__ import annotations

from functools import lru_cache

import jax
import numpy as np


@lru_cache(maxsize=256)
def _spmd(function, n_shared: int, n_batched: int, mesh, compiler_options: tuple = ()):
    """``function`` as one program over ``mesh``: each device runs it on its rows, with no communication.

    ``jax.shard_map`` over the leading axis: compiled once for every
    device, and each device's ``while_loop`` runs at its own pace (a
    sharded ``jit`` of the vmapped loop would instead all-reduce "is any
    problem still running" at every LM step).  LM's linear solves are
    ``brdffit.fitting.NormalCholesky``, which runs inside ``shard_map``.
    ``compiler_options``: XLA's options for the program, as pairs.
    """
    spec = jax.sharding.PartitionSpec
    return jax.jit(
        jax.shard_map(
            function,
            mesh=mesh,
            in_specs=(spec(),) * n_shared + (spec("problem"),) * n_batched,
            out_specs=spec("problem"),
            check_vma=False,
        ),
        compiler_options=dict(compiler_options) or None,
    )


def over_devices(function, *batched, shared=(), compiler_options: tuple = ()):
    """``function(*shared, *batched)`` with the leading axis of ``batched`` split over the devices; numpy outputs.

    ``shared`` goes to every device whole.  On one device this is a plain
    call.  On several (this process's devices), ``_spmd``; rows that do not divide evenly are
    padded with copies of the last row.  ``function`` should be one
    object per setting (``lru_cache``), or every call compiles again.
    ``compiler_options`` (pairs) apply to the program over several devices;
    on one, ``function`` is compiled as it says itself.
    """
    local = jax.local_devices()  # with several hosts, each process works on its own devices here
    mesh = jax.sharding.Mesh(np.array(local), ("problem",)) if len(local) > 1 else None
    if mesh is None:
        out = function(*shared, *batched)
        return tuple(np.asarray(a) for a in out) if isinstance(out, tuple) else np.asarray(out)
    rows = jax.tree_util.tree_leaves(batched)[0].shape[0]
    pad = -rows % mesh.size
    if pad:
        batched = jax.tree_util.tree_map(lambda a: np.concatenate([a, np.repeat(np.asarray(a)[-1:], pad, 0)]), batched)
    sharding = jax.sharding.NamedSharding(mesh, jax.sharding.PartitionSpec("problem"))
    out = _spmd(function, len(shared), len(batched), mesh, compiler_options)(
        *shared, *jax.device_put(batched, sharding)
    )
    if isinstance(out, tuple):
        return tuple(np.asarray(a)[:rows] for a in out)
    return np.asarray(out)[:rows]
