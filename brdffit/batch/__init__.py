"""Batched fits: one model, many independent problems (materials, texels), solved together.

``fit_batch(problems, model)`` runs the same Levenberg–Marquardt solver and
the same residuals as ``brdffit.fit``, but over a padded batch:

1. **Starts**, vectorised: every problem is scored on a roughness grid
   (kd, ks by two-variable non-negative least squares at each grid point),
   and the best grid point is its start; the second best is kept for a retry.
2. **Chunks**: a ``vmap`` of LM's ``while_loop`` runs every member for as
   many steps as its slowest one, so problems are solved in chunks of
   ``chunk_size`` (``lax.map`` over vmapped chunks), with at most
   ``max_steps`` steps each.
3. **Stragglers**: a problem stopped at its step limit that passes
   ``brdffit.fit``'s EDM test (``_convergence.py``) has converged; other
   problems that did not converge are solved again, from
   their second-best start and with ``retry_steps`` steps, and problems whose
   coordinate ran off to a bound (kd → 0 for a metal) are re-solved with
   that parameter held at the bound, as ``brdffit.fit`` does.  Their
   count is reported in ``BatchResult.statistics``.
4. **Blocks**: batches are streamed through in blocks of ``block_size``
   problems (one compiled shape, a progress bar), so memory is bounded.
5. **Compilation**: a batch of up to ``QUICK_COMPILE_UP_TO`` problems is
   compiled with the single fit's XLA options (quicker to compile, may run
   more slowly); a larger one with XLA's defaults (``compile_for``).

Batches run on every device JAX sees: each block's chunks are split over
the local devices with ``jax.shard_map``, one program per device (one
device: no change; on a CPU, ``brdffit.use_cpu_cores`` makes one device
per core).
Multi-host runs are JAX's own: call ``jax.distributed.initialize()`` in
every process first; each chunk is then sharded over the global mesh with a
``jax.sharding.NamedSharding`` (see the documentation page on batches).

Modules: ``_problems.py`` (padded problems), ``_starts.py`` (grid starts),
``_solve.py`` (chunks, blocks, straggler passes), ``_convergence.py`` (the EDM test at the
step limit), ``_sharding.py`` (devices),
``_fit.py`` (``fit_batch``, statuses and standard errors), ``_result.py``
(``BatchResult``, ``BatchStatus``), ``_blocks.py`` (``fit_in_blocks``: a batch
in blocks saved as they finish, resumable).
"""

from ._blocks import DEFAULT_BLOCK_PROBLEMS, fit_in_blocks
from ._fit import fit_batch
from ._problems import Problems, problems_from_arrays, problems_from_measurements
from ._result import AT_BOUND, CONVERGED, NO_DATA, NOT_CONVERGED, RETRIED, STATUS, BatchResult, BatchStatus
from ._solve import (
    BATCH_ATOL,
    BATCH_RTOL,
    COMPILE_FOR,
    DEFAULT_BLOCK,
    DEFAULT_CHUNK,
    QUICK_COMPILE_UP_TO,
    compile_choice,
)

__all__ = [
    "fit_batch",
    "fit_in_blocks",
    "DEFAULT_BLOCK_PROBLEMS",
    "Problems",
    "problems_from_arrays",
    "problems_from_measurements",
    "BatchResult",
    "BatchStatus",
    "STATUS",
    "CONVERGED",
    "RETRIED",
    "NOT_CONVERGED",
    "AT_BOUND",
    "NO_DATA",
    "BATCH_ATOL",
    "BATCH_RTOL",
    "DEFAULT_BLOCK",
    "DEFAULT_CHUNK",
    "COMPILE_FOR",
    "QUICK_COMPILE_UP_TO",
    "compile_choice",
]
