"""The chunked batched solve: LM over chunks of problems, in blocks, straggler passes and held bounds."""

from __future__ import annotations

import math
from dataclasses import replace
from functools import lru_cache, partial
from typing import NamedTuple

import jax
import jax.experimental.multihost_utils
import jax.numpy as jnp
import lineax as lx
import numpy as np
import optimistix as optx

from .. import devices
from .._choices import DEFAULT_CHUNK  # noqa: F401 — JAX-free, for the CLI's default
from .._compat import final_jacobian, result_index
from .._xla import cpu_compiler_options
from ..fitting import ParameterLayout, levenberg_marquardt, residual_function, residuals_at
from ._problems import Problems
from ._sharding import over_devices

CONTINUATION_CHUNK = 32
# LM stops when every residual and coordinate changes by < atol + rtol·|value| in a step.  Residuals
# are in noise units (chi2) or log units, so 1e-7 is far below any stderr, and it spares the
# rounding-level steps a converged LM spends rejecting steps at 1e-10.
BATCH_RTOL = 1e-7
BATCH_ATOL = 1e-7
DEFAULT_BLOCK = 16384
# fit_batch(compile_for="auto"): the batch's programs are compiled quickly (the single fit's XLA
# options) up to this many problems.  In benchmarks/bench_batch_compile.py the quick options gave the
# quicker first fit at 1,024 problems in every run, but a Cook–Torrance batch of 16,384 sometimes ran
# much slower with them: above this size XLA's defaults, as before, since there the run dominates.
COMPILE_FOR = ("auto", "compile", "run")
QUICK_COMPILE_UP_TO = 4_096


def _held(params: dict, layout: ParameterLayout, hold, held) -> dict:
    """``params`` with free parameter k replaced by ``held[k]`` where ``hold[k]`` (per problem, traceable).

    A held coordinate's column of J is then zero and LM's damped step leaves
    it alone: one compiled solver serves every pattern of parameters held at
    their bounds (a new ParameterLayout per pattern would compile one each).
    """
    params = dict(params)
    for k, (name, *_) in enumerate(layout.free):
        params[name] = jnp.where(hold[k], held[k], params[name])
    return params


def _held_residuals(u, args, layout: ParameterLayout):
    *data, hold, held = args
    return residuals_at(_held(layout.params(u), layout, hold, held), tuple(data), layout)


@lru_cache(maxsize=256)
def _held_residual_function(layout: ParameterLayout):
    return partial(_held_residuals, layout=layout)


def _solve_chunks(layout: ParameterLayout, u0, args, rtol: float, atol: float, max_steps: int):
    """LM from each row of u0 (n_chunks, chunk, P): ``lax.map`` over chunks, ``vmap`` within one.

    ``args`` are the problems' arrays followed by ``hold`` and ``held`` (see ``_held``).
    Returns the solutions, result indices, step counts, costs and JᵀJ in
    natural coordinates at the solutions (``_final_normal_matrix``).
    """
    residuals = _held_residual_function(layout)
    solver = levenberg_marquardt(rtol, atol)

    def one(u, problem):
        solution = optx.least_squares(residuals, solver, u, args=problem, max_steps=max_steps, throw=False)
        r = residuals(solution.value, problem)
        return (
            solution.value,
            result_index(solution.result),
            solution.stats["num_steps"],
            jnp.sum(r * r),
            _final_normal_matrix(layout, solution),
        )

    return jax.lax.map(lambda chunk: jax.vmap(one)(*chunk), (u0, args))


@lru_cache(maxsize=4)
def _chunks_program(compiler_options: tuple):
    """``_solve_chunks`` jitted with these XLA options (pairs; ``()``: XLA's defaults)."""
    return jax.jit(_solve_chunks, static_argnums=(0, 3, 4, 5), compiler_options=dict(compiler_options) or None)


def compile_choice(compile_for: str, count: int) -> str:
    """``"compile"`` or ``"run"``: ``compile_for`` for a batch of ``count`` problems, ``"auto"`` resolved
    (``"compile"`` up to ``QUICK_COMPILE_UP_TO`` problems).  For ``fit_in_blocks``, give the whole
    batch's count and pass the answer to each block's ``fit_batch``."""
    if compile_for not in COMPILE_FOR:
        raise ValueError(f"compile_for must be one of {', '.join(COMPILE_FOR)}, not {compile_for!r}")
    if compile_for == "auto":
        return "compile" if count <= QUICK_COMPILE_UP_TO else "run"
    return compile_for


def program_options(compile_for: str, count: int) -> tuple:
    """The XLA options of a batch of ``count`` problems' solver, as pairs (``()``: XLA's defaults).

    ``compile_for`` is ``"auto"``, ``"compile"`` or ``"run"``.  ``"compile"`` uses the single
    fit's options (``brdffit/_xla.py``: XLA:CPU's loop emitters), which compile the batch's LM
    programs more quickly but may run them more slowly (``benchmarks/bench_batch_compile.py``,
    ``docs/performance.md``); ``"run"`` keeps XLA's defaults.  ``"auto"``: ``compile_choice``.
    """
    if compile_choice(compile_for, count) == "run":
        return ()
    return tuple(sorted((cpu_compiler_options() or {}).items()))


def _final_normal_matrix(layout: ParameterLayout, solution):
    """JᵀJ in natural coordinates from the Jacobian LM holds at its solution (no new model evaluation).

    optimistix keeps ∂r/∂u at the last accepted point, which is the
    solution; each natural coordinate q_k is a function of u_k alone, so
    ∂r/∂q = ∂r/∂u · diag(1 / (dq_k/du_k)).  Where that is not finite (a
    coordinate saturated at a bound), and for mixtures (whose weights mix
    coordinates), it is NaN: ``_standard_errors`` then evaluates J
    afresh (``normal_equations_at``).
    """
    size = len(layout.free) + (layout.n_lobes - 1 if layout.weights_free else 0)
    if layout.weights_free:
        return jnp.full((size, size), jnp.nan)
    jac = lx.materialise(final_jacobian(solution)).as_matrix()
    slope = jnp.diag(jax.jacfwd(lambda u: jnp.stack([layout.params(u)[n] for n, *_ in layout.free]))(solution.value))
    gram = (jac.T @ jac) / (slope[:, None] * slope[None, :])
    return jnp.where(jnp.all(jnp.isfinite(gram)), gram, jnp.nan)


def _solve_on_devices(
    layout: ParameterLayout,
    u0: np.ndarray,
    args,
    *,
    rtol: float,
    atol: float,
    max_steps: int,
    compiler_options: tuple = (),
):
    """``_solve_chunks`` with the chunks dealt over every device (``over_devices``); numpy outputs."""
    if jax.process_count() > 1:  # several hosts: one program over the global mesh (JAX's multi-host SPMD)
        mesh = devices.mesh("problem")
        sharding = jax.sharding.NamedSharding(mesh, jax.sharding.PartitionSpec(None, "problem"))  # pyright: ignore[reportArgumentType]  # sharded: a mesh
        out = _chunks_program(compiler_options)(
            layout,
            jax.device_put(u0, sharding),
            tuple(jax.device_put(a, sharding) for a in args),
            rtol,
            atol,
            max_steps,
        )
        return tuple(np.asarray(jax.experimental.multihost_utils.process_allgather(a, tiled=True)) for a in out)
    # over several devices the solver is traced inside over_devices' one program, which takes the options
    inner = () if len(jax.local_devices()) > 1 else compiler_options
    solver = _chunk_solver(layout, rtol, atol, max_steps, inner)
    return over_devices(solver, u0, args, compiler_options=compiler_options)


@lru_cache(maxsize=256)
def _chunk_solver(layout: ParameterLayout, rtol: float, atol: float, max_steps: int, compiler_options: tuple):
    """``_solve_chunks`` of (u0, args), one object per setting (so that ``_spmd`` caches it)."""
    program = _chunks_program(compiler_options)
    return lambda u0, args: program(layout, u0, args, rtol, atol, max_steps)


@lru_cache(maxsize=64)
def normal_matrix_function(layout: ParameterLayout):
    """JᵀJ (B, P, P) in natural coordinates, per problem (``_normal_equations``); one object per layout."""
    return partial(_normal_equations, layout, False)


@lru_cache(maxsize=64)
def normal_equations_function(layout: ParameterLayout):
    """(JᵀJ, Jᵀr) in natural coordinates, per problem: what the EDM test needs; one object per layout."""
    return partial(_normal_equations, layout, True)


@partial(jax.jit, static_argnums=(0, 1))
def _normal_equations(layout: ParameterLayout, with_gradient: bool, q, args):
    """JᵀJ of the residuals in natural coordinates q (the parameters themselves), and with
    ``with_gradient`` also Jᵀr, vmapped over problems."""
    residuals = residual_function(replace(layout, natural=True))

    def one(q_one, problem):
        jac = jax.jacfwd(residuals)(q_one, problem)
        return (jac.T @ jac, jac.T @ residuals(q_one, problem)) if with_gradient else jac.T @ jac

    return jax.vmap(one)(q, args)


def normal_equations_at(layout: ParameterLayout, values: np.ndarray, problems: Problems, *, with_gradient: bool):
    """JᵀJ (B, P, P), and with ``with_gradient`` also Jᵀr (B, P), in natural coordinates at the parameter
    rows ``values`` (model order), over every device in blocks of ``DEFAULT_BLOCK``, so memory stays bounded."""
    names = layout.model.param_names
    q = values[:, [names.index(name) for name in layout.coordinate_names]]
    function = normal_equations_function(layout) if with_gradient else normal_matrix_function(layout)
    parts = [
        over_devices(
            function,
            q[begin : begin + DEFAULT_BLOCK],
            tuple(problems.take(slice(begin, begin + DEFAULT_BLOCK)).as_args()),
        )
        for begin in range(0, len(problems), DEFAULT_BLOCK)
    ]
    if with_gradient:
        return tuple(np.concatenate([np.asarray(part[k]) for part in parts]) for k in range(2))
    return np.concatenate([np.asarray(part) for part in parts])


def no_holds(layout: ParameterLayout, count: int) -> tuple[np.ndarray, np.ndarray]:
    return np.zeros((count, len(layout.free)), bool), np.zeros((count, len(layout.free)))


class BatchSolutions(NamedTuple):
    """What a batch's solve returns, one row per problem (numpy): the coordinates ``u`` (B, P),
    optimistix's result indices (0: converged), the steps taken, the costs Σ r², and JᵀJ in natural
    coordinates (B, P, P; NaN where the solver's Jacobian could not be used)."""

    u: np.ndarray
    results: np.ndarray
    steps: np.ndarray
    cost: np.ndarray
    gram: np.ndarray


def _run(
    layout: ParameterLayout,
    u0: np.ndarray,
    problems: Problems,
    *,
    chunk: int,
    block: int,
    rtol,
    atol,
    max_steps,
    holds,
    progress=None,
    whole=False,
    compiler_options: tuple = (),
) -> BatchSolutions:
    """Solve every problem from u0 in blocks of ``block`` (padded to whole chunks); numpy outputs.

    ``holds``: (hold, held) arrays (B, n_free) of parameters held at values (see ``_held``).
    With several devices, each block holds a multiple of the device count of chunks.
    """
    n_devices = len(jax.devices())  # every block: a multiple of the device count of chunks
    hosts = jax.process_count() > 1  # then each chunk is split over the global mesh: its width too
    if hosts:
        chunk = max(n_devices, int(math.ceil(chunk / n_devices)) * n_devices)
    total = len(problems)
    block = max(chunk, int(math.ceil(block / chunk)) * chunk)
    out_u = np.empty_like(u0)
    out_status, out_steps, out_cost = np.empty(total, int), np.empty(total, int), np.empty(total)
    out_gram = None
    args_all = problems.as_args() + tuple(holds)
    for begin in range(0, total, block):
        size, width = _bucket(min(block, total - begin), chunk, block, n_devices if hosts else 1, whole=whole)
        n_chunks = int(math.ceil(size / width / n_devices)) * n_devices
        size = n_chunks * width
        index = np.arange(begin, begin + size)
        index = np.where(index < total, index, begin)  # pad the last block with copies of its first problem

        def shaped(a, index=index, n_chunks=n_chunks, width=width):
            return a[index].reshape(n_chunks, width, *a.shape[1:])

        u, status, steps, cost, gram = (
            a.reshape(size, *a.shape[2:])
            for a in _solve_on_devices(
                layout,
                shaped(u0),
                tuple(shaped(a) for a in args_all),
                rtol=rtol,
                atol=atol,
                max_steps=max_steps,
                compiler_options=compiler_options,
            )
        )
        count = min(block, total - begin)
        done = slice(begin, begin + count)
        if out_gram is None:
            out_gram = np.empty((total, *gram.shape[1:]))
        out_u[done], out_status[done], out_steps[done], out_cost[done] = (
            u[:count],
            status[:count],
            steps[:count],
            cost[:count],
        )
        out_gram[done] = gram[:count]
        if progress is not None:
            progress.update(count)
    return BatchSolutions(out_u, out_status, out_steps, out_cost, out_gram)  # pyright: ignore[reportArgumentType]  # set in the first block


def _bucket(count: int, chunk: int, block: int, multiple: int = 1, whole: bool = False) -> tuple[int, int]:
    """(padded size, chunk width) for ``count`` problems: powers of two times ``multiple``.

    Shapes are static under jit: rounding sizes to a few buckets bounds the
    number of compilations (the straggler passes see every size), and a few
    stragglers get a narrow chunk instead of a full one that would run all
    its padding for their many steps.  ``whole``: whole chunks, no power of
    two (the first pass over a batch: one shape, little padding).
    """
    width = min(chunk, multiple * (1 << max(int(math.ceil(count / multiple)) - 1, 0).bit_length()))
    chunks = int(math.ceil(count / width))
    if whole:
        return min(block, width * chunks), width
    return min(block, width * (1 << max(chunks - 1, 0).bit_length())), width


def solve_phased(
    layout: ParameterLayout,
    u0: np.ndarray,
    problems: Problems,
    *,
    first: int,
    max_steps: int,
    progress=None,
    holds=None,
    **kwargs,
) -> BatchSolutions:
    """Every problem gets ``first`` steps; only those still running continue, compacted, to ``max_steps``.

    A vmapped ``while_loop`` runs as long as its slowest member, and a
    converged LM spends its last steps rejecting steps at rounding level, so
    one slow problem in a chunk would hold all the others.
    """
    first = min(first, max_steps)
    holds = holds if holds is not None else no_holds(layout, len(problems))
    u, result, steps, cost, gram = _run(
        layout, u0, problems, max_steps=first, progress=progress, whole=True, holds=holds, **kwargs
    )
    running = np.flatnonzero(result != 0)
    if running.size and max_steps > first:
        # narrower chunks for the few that continue: each chunk runs as long as its slowest member
        kwargs = dict(kwargs, chunk=min(kwargs["chunk"], CONTINUATION_CHUNK))
        u_more, result_more, steps_more, cost_more, gram_more = _run(
            layout,
            u[running],
            problems.take(running),
            max_steps=max_steps - first,
            holds=tuple(h[running] for h in holds),
            **kwargs,  # pyright: ignore[reportArgumentType]  # keywords of _run
        )
        u[running], result[running], cost[running], gram[running] = u_more, result_more, cost_more, gram_more
        steps[running] += steps_more
    return BatchSolutions(u, result, steps, cost, gram)
