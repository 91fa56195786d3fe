"""Batched fits: one model, many independent problems (materials, texels), solved together.

``fit_batch(problems, model)`` runs the same Levenberg–Marquardt solver and
the same residuals as :func:`brdffit.fit`, but over a padded batch:

1. **Starts**, vectorised: every problem is scored on a roughness grid
   (kd, ks by two-variable non-negative least squares at each grid point),
   and the best grid point is its start; the second best is kept for a retry.
2. **Chunks**: a ``vmap`` of LM's ``while_loop`` runs every member for as
   many steps as its slowest one, so problems are solved in chunks of
   ``chunk_size`` (``lax.map`` over vmapped chunks), with at most
   ``max_steps`` steps each.
3. **Stragglers**: problems that did not converge are solved again, from
   their second-best start and with ``retry_steps`` steps, and problems whose
   coordinate ran off to a bound (kd → 0 for a metal) are re-solved with
   that parameter held at the bound, as :func:`brdffit.fit` does.  Their
   count is reported in :attr:`BatchResult.statistics`.
4. **Blocks**: batches are streamed through in blocks of ``block_size``
   problems (one compiled shape, a progress bar), so memory is bounded.

Batches run on every device JAX sees: each block's chunks are dealt over
the local devices, one asynchronous call per device (one device: no change;
on a CPU, :func:`brdffit.use_cpu_cores` makes one device per core).
Multi-host runs are JAX's own: call ``jax.distributed.initialize()`` in
every process first; each chunk is then sharded over the global mesh with a
:class:`jax.sharding.NamedSharding` (see the README, "Scale").
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from functools import lru_cache, partial
from typing import Any, Mapping, Sequence

import jax
import jax.experimental.multihost_utils
import jax.numpy as jnp
import numpy as np
import lineax as lx
import optimistix as optx

from . import devices, init as initial
from ._numerics import float64
from .data import Measurements
from .fit import Layout, _bounds_for, _check_names, residual_function, residuals_at
from .geometry import directions_from_degrees
from .models import Model, get
from .params import to_unbounded, transform_for
from .residuals import LOSSES, loss_terms, residual_vector, sample_mask
from .solver import levenberg_marquardt

STATUS = ("converged", "converged_on_retry", "not_converged", "at_bound", "no_data")
CONVERGED, RETRIED, NOT_CONVERGED, AT_BOUND, NO_DATA = range(len(STATUS))
DEFAULT_CHUNK = 256
CONTINUATION_CHUNK = 32
# LM stops when every residual and coordinate changes by < atol + rtol·|value| in a step.  Residuals
# are in noise units (chi2) or log units, so 1e-7 is far below any stderr, and it spares the
# rounding-level steps a converged LM spends rejecting steps at 1e-10.
BATCH_RTOL = 1e-7
BATCH_ATOL = 1e-7
DEFAULT_BLOCK = 16384
# A problem that did not converge with a coordinate past these (a value within ~1e-4 of the
# span from its bound) is solved again with that parameter held at the bound; the held
# solution is kept only if its cost is no worse.
BOUND_U = 9.0


# -- problems ---------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class Problems:
    """A padded batch of least-squares problems for one residual form.

    Arrays have a leading batch axis B and a padded sample axis N: ``wi``,
    ``wo`` (B, N, 3) unit vectors; ``y``, ``factor``, ``offset``, ``slope``
    (B, N, C).  Padding and masked samples have ``factor`` = 0, so they add
    nothing to any residual.  ``n_values`` (B,) counts the weighted values.
    """

    wi: np.ndarray
    wo: np.ndarray
    y: np.ndarray
    factor: np.ndarray
    offset: np.ndarray
    slope: np.ndarray
    logarithmic: bool
    loss: str
    n_values: np.ndarray

    def __len__(self) -> int:
        return self.y.shape[0]

    @property
    def channels(self) -> int:
        return self.y.shape[-1]

    @property
    def n_samples(self) -> int:
        return self.y.shape[1]

    def take(self, index) -> "Problems":
        """The problems at ``index`` (an index array or slice)."""
        return Problems(self.wi[index], self.wo[index], self.y[index], self.factor[index], self.offset[index],
                        self.slope[index], self.logarithmic, self.loss, self.n_values[index])

    def as_args(self):
        return (self.wi, self.wo, self.y, self.factor, self.offset, self.slope)


def problems_from_arrays(wi, wo, values, *, stderr=None, weight=None, loss: str | None = None) -> Problems:
    """Problems from arrays: ``wi``, ``wo`` (B, N, 3) or (N, 3) shared; ``values`` (B, N) or (B, N, C).

    ``weight`` (B, N) ≥ 0 masks samples (0 = unused, e.g. padding or a texel
    a light does not reach); ``stderr`` like ``values`` enables the chi2
    loss, which is then the default (else ``log``).
    """
    values = np.asarray(values, float)
    if values.ndim == 2:
        values = values[..., None]
    if values.ndim != 3 or values.shape[-1] not in (1, 3):
        raise ValueError(f"values must be (B, N) or (B, N, 3), not {values.shape}")
    batch, n = values.shape[:2]
    wi, wo = (np.broadcast_to(np.asarray(w, float), (batch, n, 3)) for w in (wi, wo))
    weight = np.ones((batch, n)) if weight is None else np.broadcast_to(np.asarray(weight, float), (batch, n))
    if np.any(~np.isfinite(weight)) or np.any(weight < 0):
        raise ValueError("weights must be finite and ≥ 0")
    if stderr is not None:
        stderr = np.broadcast_to(np.asarray(stderr, float).reshape(values.shape), values.shape)
        used_stderr = stderr[weight > 0]
        if not np.all(np.isfinite(used_stderr) & (used_stderr > 0)):
            raise ValueError("stderr must be finite and > 0 wherever the weight is > 0")
        stderr = np.where(weight[..., None] > 0, stderr, 1.0)
    loss = loss or ("chi2" if stderr is not None else "log")
    if loss not in LOSSES:
        raise ValueError(f"unknown loss {loss!r}; losses: {', '.join(LOSSES)}")
    if loss == "chi2" and stderr is None:
        raise ValueError("loss 'chi2' needs stderr")
    used = (weight > 0) & (wi[..., 2] > 0) & (wo[..., 2] > 0)
    values = np.where(used[..., None] & np.isfinite(values), values, 0.0)
    cos_i = np.clip(wi[..., 2:3], 0.0, 1.0)
    sin_i, sin_o = np.sqrt(1.0 - cos_i**2), np.sqrt(1.0 - np.clip(wo[..., 2:3], 0.0, 1.0) ** 2)
    factor, offset, slope, logarithmic = loss_terms(loss, values, stderr, np.where(used, weight, 0.0)[..., None],
                                                    cos_i, sin_i, sin_o, used)
    factor = np.where(used[..., None], factor, 0.0)
    n_values = np.sum(factor != 0, axis=(1, 2))
    return Problems(np.ascontiguousarray(wi), np.ascontiguousarray(wo), values, factor, offset, slope, logarithmic,
                    loss, n_values)


def problems_from_measurements(measurements: Sequence[Measurements], *, loss: str | None = None,
                               theta_max: float | None = None, retro_hole: float | None = None) -> Problems:
    """Pad several :class:`Measurements` (any sample counts, same channels) into one batch."""
    measurements = list(measurements)
    if not measurements:
        raise ValueError("no measurements to fit")
    channels = {m.channels for m in measurements}
    if len(channels) != 1:
        raise ValueError("all measurements of a batch need the same channels (mono or RGB)")
    with_stderr = [m.stderr is not None for m in measurements]
    if loss in (None, "chi2") and any(with_stderr) and not all(with_stderr):
        raise ValueError("some measurements have stderr and some do not: give loss= explicitly")
    n = max(len(m) for m in measurements)
    c = channels.pop()
    batch = len(measurements)
    wi, wo = np.tile([0.0, 0.0, 1.0], (batch, n, 1)), np.tile([0.0, 0.0, 1.0], (batch, n, 1))
    values, weight = np.zeros((batch, n, c)), np.zeros((batch, n))
    stderr = np.ones((batch, n, c)) if all(with_stderr) else None
    for b, m in enumerate(measurements):
        k = len(m)
        wi[b, :k], wo[b, :k] = directions_from_degrees(m.theta_i, m.phi_i, m.theta_o, m.phi_o)
        values[b, :k] = m.values.reshape(k, -1)
        weight[b, :k] = np.where(sample_mask(m, theta_max, retro_hole), 1.0 if m.weight is None else m.weight, 0.0)
        if stderr is not None:
            stderr[b, :k] = m.stderr.reshape(k, -1)
    return problems_from_arrays(wi, wo, values, stderr=stderr, weight=weight, loss=loss)


# -- the result -------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class BatchResult:
    """Arrays over the batch: ``values`` and ``stderr`` (B, P) in ``names`` order, ``status`` (B,).

    ``stderr`` is NaN where a parameter is fixed, at a bound or not
    determined.  ``status`` indexes :data:`STATUS`.
    """

    model: Model
    loss: str
    names: tuple[str, ...]
    values: np.ndarray
    stderr: np.ndarray
    status: np.ndarray
    steps: np.ndarray
    chi2: np.ndarray
    dof: np.ndarray
    starts: np.ndarray
    statistics: dict[str, Any] = field(default_factory=dict)

    def __len__(self) -> int:
        return self.values.shape[0]

    @property
    def converged(self) -> np.ndarray:
        return np.isin(self.status, (CONVERGED, RETRIED, AT_BOUND))

    @property
    def reduced_chi2(self) -> np.ndarray:
        return self.chi2 / np.maximum(self.dof, 1)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.values[:, self.names.index(name)]

    def error(self, name: str) -> np.ndarray:
        return self.stderr[:, self.names.index(name)]

    def params(self, index: int) -> dict[str, float]:
        """Problem ``index``'s parameters as a dict."""
        return {name: float(v) for name, v in zip(self.names, self.values[index])}

    def status_counts(self) -> dict[str, int]:
        return {name: int(np.sum(self.status == code)) for code, name in enumerate(STATUS)}

    def summary(self) -> str:
        s = self.statistics
        lines = [f"[[Batch fit]] {self.model.name}, loss '{self.loss}': {len(self)} problems of "
                 f"{s.get('n_samples', '?')} samples × {self.model.channels} channel(s)"]
        counts = self.status_counts()
        lines.append("    status: " + ", ".join(f"{k} {v}" for k, v in counts.items() if v))
        if s.get("seconds"):
            lines.append(f"    time: {s['seconds']:.2f} s ({len(self) / s['seconds']:,.0f} fits/s), "
                         f"steps median {s['steps_median']:.0f}, max {s['steps_max']}")
        ok = self.converged
        lines.append(f"    {'parameter':<12}{'median':>12}{'p05':>12}{'p95':>12}{'median stderr':>15}")
        for k, name in enumerate(self.names):
            v = self.values[ok, k]
            e = self.stderr[ok, k]
            if not v.size:
                continue
            finite = e[np.isfinite(e)]
            lines.append(f"    {name:<12}{np.median(v):>12.5g}{np.quantile(v, 0.05):>12.5g}"
                         f"{np.quantile(v, 0.95):>12.5g}{(np.median(finite) if finite.size else math.nan):>15.4g}")
        return "\n".join(lines)


# -- starts -----------------------------------------------------------------------

def _shape_grid(model: Model, fix: Mapping[str, float], count: int,
                roughness: tuple[float, float] = (0.02, 1.0)) -> list[dict[str, float]]:
    """Data-independent shape starts: ``count`` Beckmann-equivalent roughness values σ, geometric over
    ``roughness`` (other lobes through :func:`brdffit.init.shape_from_sigma`).

    Mixtures take ordered combinations of a coarser grid (see :func:`brdffit.init.starting_shapes`).
    """
    if model.is_mixture:
        grid = initial.starting_shapes(model, 0.2, max(count // 2, len(model.lobes)))
    else:
        grid = [initial.shape_from_sigma(model.lobes[0].name, float(s)) for s in np.geomspace(*roughness, count)]
    weights = {f"w_{k}": 1.0 / len(model.lobes) for k in range(len(model.lobes))} if model.is_mixture else {}
    return [{**model.defaults(), **shape, **weights, **fix} for shape in grid]


@partial(jax.jit, static_argnums=(0, 1))
def _score_grid(model: Model, logarithmic: bool, shapes, wi, wo, y, factor, offset, slope):
    """For each problem and grid shape: (kd, ks) per channel and the cost of that start.

    ``shapes`` maps every parameter name to a (G,) array (kd, ks ignored).
    Returns kd, ks (B, G, C) and costs (B, G).  kd, ks solve the weighted
    linear least squares in f (for log forms weighted by 1/y, which they
    approximate) from inner products, without (B, G, N, C) temporaries.
    """
    def lobe(shape):
        return model.specular(shape, wi, wo)  # (B, N)

    lobes = jax.vmap(lobe)({k: v for k, v in shapes.items()})  # (G, B, N)
    valid = ((wi[..., 2] > 0) & (wo[..., 2] > 0)).astype(y.dtype)
    lobes = jnp.where(jnp.isfinite(lobes), lobes, 0.0) * valid[None]  # (G, B, N)
    weights = factor / jnp.maximum(jnp.abs(y), offset + 1e-300) if logarithmic else factor  # (B, N, C)
    w2 = weights * weights
    target = y * w2
    aa = jnp.sum(w2, axis=1) / jnp.pi**2  # (B, C): column a = w/π
    at = jnp.sum(target, axis=1) / jnp.pi
    tt = jnp.sum(target * y, axis=1)
    bb = jnp.einsum("gbn,bnc->bgc", lobes * lobes, w2)  # column b = w·S
    ab = jnp.einsum("gbn,bnc->bgc", lobes, w2) / jnp.pi
    bt = jnp.einsum("gbn,bnc->bgc", lobes, target)
    kd, ks = initial.nonnegative_pair(aa[:, None], bb, ab, at[:, None], bt, tt[:, None])  # (B, G, C)
    kd = jnp.clip(kd, 1e-4, 0.95)
    ks = jnp.maximum(ks, 1e-6)

    def cost(kd_g, ks_g, lobe_g, y_, f_, o_, s_):  # one problem, one grid point
        prediction = kd_g / jnp.pi + ks_g * lobe_g[:, None]  # (N, C); masked samples have factor 0
        r = residual_vector(prediction, y_, f_, o_, s_, logarithmic)
        return jnp.sum(r * r)

    per_grid = jax.vmap(cost, (0, 0, 0, None, None, None, None))
    costs = jax.vmap(per_grid, (0, 0, 1, 0, 0, 0, 0))(kd, ks, lobes, y, factor, offset, slope)
    return kd, ks, jnp.where(jnp.isfinite(costs), costs, jnp.inf)


def _starts(model, layout: Layout, problems: Problems, fix, limits, count, roughness=(0.02, 1.0)):
    """(best, second) start values (B, P) in model parameter order, by scoring a roughness grid."""
    grid = _shape_grid(model, fix, count, roughness)
    shapes = {name: np.asarray([g[name] for g in grid], float) for name in model.param_names}
    kd, ks, costs = _over_devices(_grid_scorer(model, problems.logarithmic), *problems.as_args(), shared=(shapes,))
    order = np.argsort(costs, axis=1)
    picks = []
    channel_suffix = [""] if model.channels == 1 else ["_r", "_g", "_b"]
    for rank in (0, min(1, len(grid) - 1)):
        g = order[:, rank]
        values = np.empty((len(problems), len(model.param_names)))
        for p, name in enumerate(model.param_names):
            if name.startswith(("kd", "ks")) and name[:2] in ("kd", "ks") and name[2:] in channel_suffix:
                source = kd if name.startswith("kd") else ks
                values[:, p] = source[np.arange(len(problems)), g, channel_suffix.index(name[2:])]
            else:
                values[:, p] = np.asarray(shapes[name])[g]
            if name in fix:
                values[:, p] = fix[name]
            lower, upper = limits[name]
            span = (upper - lower) if np.isfinite(upper) else np.maximum(np.abs(values[:, p]), 1.0)
            values[:, p] = np.clip(values[:, p], lower + 1e-7 * span, upper - 1e-7 * span)
        picks.append(values)
    return picks


def _unbounded(layout: Layout, values: np.ndarray) -> np.ndarray:
    """Vectorised :meth:`Layout.unbounded` over rows of ``values`` (model parameter order)."""
    names = layout.model.param_names
    columns = []
    for name, kind, lower, upper in layout.free:
        column = values[:, names.index(name)]
        columns.append(np.array([to_unbounded(kind, v, lower, upper) for v in column])
                       if kind not in ("logit", "log_logit", "log") else _fast_unbounded(kind, column, lower, upper))
    if layout.weights_free:
        weights = np.maximum(np.stack([values[:, names.index(f"w_{k}")] for k in range(layout.n_lobes)], 1), 1e-12)
        columns += list(np.log(weights[:, 1:] / weights[:, :1]).T)
    return np.stack(columns, axis=1) if columns else np.zeros((len(values), 0))


def _fast_unbounded(kind, p, lower, upper, margin=1e-9):
    if kind == "log":
        return np.log(np.maximum(p, margin * np.maximum(np.abs(p), 1.0)))
    if kind == "logit":
        x = (p - lower) / (upper - lower)
    else:
        x = (np.log(p) - math.log(lower)) / (math.log(upper) - math.log(lower))
    x = np.clip(x, margin, 1.0 - margin)
    return np.log(x) - np.log1p(-x)


# -- solving ----------------------------------------------------------------------

def _held(params: dict, layout: Layout, hold, held) -> dict:
    """``params`` with free parameter k replaced by ``held[k]`` where ``hold[k]`` (per problem, traceable).

    A held coordinate's column of J is then zero and LM's damped step leaves
    it alone: one compiled solver serves every pattern of parameters held at
    their bounds (a new Layout per pattern would compile one each).
    """
    params = dict(params)
    for k, (name, *_) in enumerate(layout.free):
        params[name] = jnp.where(hold[k], held[k], params[name])
    return params


def _held_residuals(u, args, layout: Layout):
    *data, hold, held = args
    return residuals_at(_held(layout.params(u), layout, hold, held), tuple(data), layout)


@lru_cache(maxsize=256)
def _held_residual_function(layout: Layout):
    return partial(_held_residuals, layout=layout)


@partial(jax.jit, static_argnums=(0, 3, 4, 5))
def _solve_chunks(layout: Layout, u0, args, rtol: float, atol: float, max_steps: int):
    """LM from each row of u0 (n_chunks, chunk, P): ``lax.map`` over chunks, ``vmap`` within one.

    ``args`` are the problems' arrays followed by ``hold`` and ``held`` (see :func:`_held`).
    Returns the solutions, result indices, step counts, costs and JᵀJ in
    natural coordinates at the solutions (:func:`_final_normal_matrix`).
    """
    residuals = _held_residual_function(layout)
    solver = levenberg_marquardt(rtol, atol)

    def one(u, problem):
        solution = optx.least_squares(residuals, solver, u, args=problem, max_steps=max_steps, throw=False)
        r = residuals(solution.value, problem)
        return (solution.value, solution.result._value, solution.stats["num_steps"], jnp.sum(r * r),
                _final_normal_matrix(layout, solution))

    return jax.lax.map(lambda chunk: jax.vmap(one)(*chunk), (u0, args))


def _final_normal_matrix(layout: Layout, solution):
    """JᵀJ in natural coordinates from the Jacobian LM holds at its solution (no new model evaluation).

    optimistix keeps ∂r/∂u at the last accepted point, which is the
    solution; each natural coordinate q_k is a function of u_k alone, so
    ∂r/∂q = ∂r/∂u · diag(1 / (dq_k/du_k)).  Where that is not finite (a
    coordinate saturated at a bound), and for mixtures (whose weights mix
    coordinates), it is NaN: :func:`_standard_errors` then evaluates J
    afresh (:func:`_batched_normal_matrix`).
    """
    size = len(layout.free) + (layout.n_lobes - 1 if layout.weights_free else 0)
    if layout.weights_free:
        return jnp.full((size, size), jnp.nan)
    jac = lx.materialise(solution.state.f_info.jac).as_matrix()
    slope = jnp.diag(jax.jacfwd(lambda u: jnp.stack([layout.params(u)[n] for n, *_ in layout.free]))(solution.value))
    gram = (jac.T @ jac) / (slope[:, None] * slope[None, :])
    return jnp.where(jnp.all(jnp.isfinite(gram)), gram, jnp.nan)


def _solve_on_devices(layout: Layout, u0: np.ndarray, args, rtol: float, atol: float, max_steps: int):
    """:func:`_solve_chunks` with the chunks dealt over every device (:func:`_over_devices`); numpy outputs."""
    if jax.process_count() > 1:  # several hosts: one program over the global mesh (JAX's multi-host SPMD)
        mesh = devices.mesh("problem")
        sharding = jax.sharding.NamedSharding(mesh, jax.sharding.PartitionSpec(None, "problem"))
        out = _solve_chunks(layout, jax.device_put(u0, sharding), tuple(jax.device_put(a, sharding) for a in args),
                            rtol, atol, max_steps)
        return tuple(np.asarray(jax.experimental.multihost_utils.process_allgather(a, tiled=True)) for a in out)
    return _over_devices(_chunk_solver(layout, rtol, atol, max_steps), u0, args)


@lru_cache(maxsize=256)
def _chunk_solver(layout: Layout, rtol: float, atol: float, max_steps: int):
    """:func:`_solve_chunks` of (u0, args), one object per setting (so that :func:`_spmd` caches it)."""
    return lambda u0, args: _solve_chunks(layout, u0, args, rtol, atol, max_steps)


@lru_cache(maxsize=64)
def _grid_scorer(model: Model, logarithmic: bool):
    return partial(_score_grid, model, logarithmic)


@lru_cache(maxsize=64)
def _normal_matrix_function(layout: Layout):
    return partial(_normal_matrices, layout)


@lru_cache(maxsize=256)
def _spmd(function, n_shared: int, n_batched: int, mesh):
    """``function`` as one program over ``mesh``: each device runs it on its rows, with no communication.

    ``jax.shard_map`` over the leading axis: compiled once for every
    device, and each device's ``while_loop`` runs at its own pace (a
    sharded ``jit`` of the vmapped loop would instead all-reduce "is any
    problem still running" at every LM step).  LM's linear solves are
    :class:`brdffit.solver.NormalCholesky`, which runs inside ``shard_map``.
    """
    spec = jax.sharding.PartitionSpec
    return jax.jit(jax.shard_map(function, mesh=mesh, in_specs=(spec(),) * n_shared + (spec("problem"),) * n_batched,
                                 out_specs=spec("problem"), check_vma=False))


def _over_devices(function, *batched, shared=()):
    """``function(*shared, *batched)`` with the leading axis of ``batched`` split over the devices; numpy outputs.

    ``shared`` goes to every device whole.  On one device this is a plain
    call.  On several (this process's devices), :func:`_spmd`; rows that do not divide evenly are
    padded with copies of the last row.  ``function`` should be one
    object per setting (``lru_cache``), or every call compiles again.
    """
    local = jax.local_devices()  # with several hosts, each process works on its own devices here
    mesh = jax.sharding.Mesh(np.array(local), ("problem",)) if len(local) > 1 else None
    if mesh is None:
        out = function(*shared, *batched)
        return tuple(np.asarray(a) for a in out) if isinstance(out, tuple) else np.asarray(out)
    rows = jax.tree_util.tree_leaves(batched)[0].shape[0]
    pad = -rows % mesh.size
    if pad:
        batched = jax.tree_util.tree_map(lambda a: np.concatenate([a, np.repeat(np.asarray(a)[-1:], pad, 0)]),
                                         batched)
    sharding = jax.sharding.NamedSharding(mesh, jax.sharding.PartitionSpec("problem"))
    out = _spmd(function, len(shared), len(batched), mesh)(*shared, *jax.device_put(batched, sharding))
    if isinstance(out, tuple):
        return tuple(np.asarray(a)[:rows] for a in out)
    return np.asarray(out)[:rows]


@partial(jax.jit, static_argnums=0)
def _normal_matrices(layout: Layout, q, args):
    """JᵀJ of the residuals in natural coordinates q (the parameters themselves), vmapped over problems."""
    natural = replace(layout, natural=True)

    def one(q_one, problem):
        jac = jax.jacfwd(residual_function(natural))(q_one, problem)
        return jac.T @ jac

    return jax.vmap(one)(q, args)


def _no_holds(layout: Layout, count: int) -> tuple[np.ndarray, np.ndarray]:
    return np.zeros((count, len(layout.free)), bool), np.zeros((count, len(layout.free)))


def _run(layout: Layout, u0: np.ndarray, problems: Problems, *, chunk: int, block: int, rtol, atol, max_steps,
         holds, progress=None, whole=False):
    """Solve every problem from u0 in blocks of ``block`` (padded to whole chunks); numpy outputs.

    ``holds``: (hold, held) arrays (B, n_free) of parameters held at values (see :func:`_held`).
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
        shaped = lambda a: a[index].reshape(n_chunks, width, *a.shape[1:])  # noqa: E731
        u, status, steps, cost, gram = (a.reshape(size, *a.shape[2:]) for a in _solve_on_devices(
            layout, shaped(u0), tuple(shaped(a) for a in args_all), rtol, atol, max_steps))
        count = min(block, total - begin)
        done = slice(begin, begin + count)
        if out_gram is None:
            out_gram = np.empty((total, *gram.shape[1:]))
        out_u[done], out_status[done], out_steps[done], out_cost[done] = u[:count], status[:count], steps[:count], \
            cost[:count]
        out_gram[done] = gram[:count]
        if progress is not None:
            progress.update(count)
    return out_u, out_status, out_steps, out_cost, out_gram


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


def _phased(layout: Layout, u0: np.ndarray, problems: Problems, *, first: int, max_steps: int, progress=None,
            holds=None, **kwargs):
    """Every problem gets ``first`` steps; only those still running continue, compacted, to ``max_steps``.

    A vmapped ``while_loop`` runs as long as its slowest member, and a
    converged LM spends its last steps rejecting steps at rounding level, so
    one slow problem in a chunk would hold all the others.
    """
    first = min(first, max_steps)
    holds = holds if holds is not None else _no_holds(layout, len(problems))
    u, result, steps, cost, gram = _run(layout, u0, problems, max_steps=first, progress=progress, whole=True,
                                        holds=holds, **kwargs)
    running = np.flatnonzero(result != 0)
    if running.size and max_steps > first:
        # narrower chunks for the few that continue: each chunk runs as long as its slowest member
        kwargs = dict(kwargs, chunk=min(kwargs["chunk"], CONTINUATION_CHUNK))
        u_more, result_more, steps_more, cost_more, gram_more = _run(
            layout, u[running], problems.take(running), max_steps=max_steps - first,
            holds=tuple(h[running] for h in holds), **kwargs)
        u[running], result[running], cost[running], gram[running] = u_more, result_more, cost_more, gram_more
        steps[running] += steps_more
    return u, result, steps, cost, gram


def _near_bounds(layout: Layout, u: np.ndarray) -> np.ndarray:
    """(B, n_free) int: 0 inside, −1 near the lower bound, +1 near the upper."""
    side = np.zeros((u.shape[0], len(layout.free)), int)
    for k, (_, kind, lower, upper) in enumerate(layout.free):
        if kind in ("logit", "log_logit"):
            # p = lower + (upper − lower)·sigmoid(u) ≈ lower + (upper − lower)·eᵘ near the lower bound: over a
            # wide range (an exponent n in [0, 10⁶]) u = −9 is still n = 123, so the threshold is set in p:
            # p − lower < e⁻⁹ · min(upper − lower, 1)
            low = -BOUND_U - (math.log(max(upper - lower, 1.0)) if kind == "logit" else 0.0)
            side[:, k] = np.where(u[:, k] < low, -1, np.where(u[:, k] > BOUND_U, 1, 0))
        elif kind in ("log", "shifted_log"):
            side[:, k] = np.where(u[:, k] < -BOUND_U, -1, 0)
    return side


@float64
def fit_batch(problems: Problems | Sequence[Measurements], model: Model | str, *, loss: str | None = None,
              fix: Mapping[str, float] | None = None, bounds: Mapping[str, Sequence[float]] | None = None,
              starts: np.ndarray | None = None, grid: int = 6, roughness: tuple[float, float] = (0.02, 1.0),
              chunk_size: int = DEFAULT_CHUNK,
              block_size: int = DEFAULT_BLOCK, first_steps: int = 8, max_steps: int = 100,
              retry_steps: int = 300, rtol: float = BATCH_RTOL, atol: float = BATCH_ATOL, progress: bool = False,
              options: Mapping[str, Any] | None = None) -> BatchResult:
    """Fit ``model`` to every problem of a batch; return a :class:`BatchResult` of arrays.

    ``problems`` is a :class:`Problems` (see :func:`problems_from_arrays`) or
    a list of :class:`Measurements` (padded here; then ``loss`` picks the
    residual form as in :func:`brdffit.fit`).  ``starts`` (B, P) overrides the
    grid starts (values in ``model.param_names`` order); ``grid`` starts span
    the Beckmann-equivalent ``roughness`` range (widen it for mirror-like
    materials, e.g. (0.002, 1) for MERL's acrylics).  ``max_steps`` caps
    the first pass; non-converged problems get ``retry_steps`` more from
    their second-best start.  ``progress=True`` shows a progress bar.
    """
    started = time.perf_counter()
    if not isinstance(problems, Problems):
        problems = problems_from_measurements(problems, loss=loss)
    elif loss is not None and loss != problems.loss:
        raise ValueError(f"these problems were prepared for loss {problems.loss!r}, not {loss!r}")
    if isinstance(model, str):
        model = get(model, channels=problems.channels, **dict(options or {}))
    elif model.channels != problems.channels:
        raise ValueError(f"model has {model.channels} channel(s), the data {problems.channels}")
    if not len(problems):
        raise ValueError("an empty batch")
    fix = {k: float(v) for k, v in _check_names("fix", fix, model).items()}
    limits = _bounds_for(model, _check_names("bounds", bounds, model))
    for name, value in fix.items():
        model.spec[name].check(value)
    weight_names = [f"w_{k}" for k in range(len(model.lobes))] if model.is_mixture else []
    if any(w in fix for w in weight_names):
        raise ValueError("fit_batch fits mixture weights; fixed weights are not supported in batches")
    free = tuple((spec.name, transform_for(spec, *limits[spec.name]), *limits[spec.name])
                 for spec in model.param_specs if spec.name not in fix and spec.name not in weight_names)
    layout = Layout(model, free, tuple(sorted(fix.items())), bool(weight_names), problems.logarithmic)

    if starts is None:
        if not 0 < roughness[0] < roughness[1]:
            raise ValueError(f"roughness must be (low, high) with 0 < low < high, not {roughness}")
        best, second = _starts(model, layout, problems, fix, limits, int(grid), tuple(map(float, roughness)))
    else:
        best = np.asarray(starts, float)
        if best.shape != (len(problems), len(model.param_names)):
            raise ValueError(f"starts must be ({len(problems)}, {len(model.param_names)}) in the order "
                             f"{', '.join(model.param_names)}")
        second = best
    u0 = _unbounded(layout, best)
    solve = partial(_phased, chunk=chunk_size, block=block_size, rtol=rtol, atol=atol, first=int(first_steps))
    bar = _progress_bar(len(problems), f"fit {model.name}") if progress else None
    try:
        u, result, steps, cost, gram = solve(layout, u0, problems, max_steps=int(max_steps), progress=bar)
    finally:
        if bar is not None:
            bar.close()
    has_data = problems.n_values > layout.n_free
    status = np.where(result == 0, CONVERGED, NOT_CONVERGED)
    status = np.where(np.isfinite(cost), status, NOT_CONVERGED)

    # stragglers: a bound held where a coordinate ran off to it, else another start and more steps,
    # then a bound held again for those the retry drove to one
    held_mask = np.zeros((len(problems), len(layout.free)), bool)
    sides = _near_bounds(layout, u)
    values = _values_in_model_order(layout, u)
    hold = partial(_hold_bounds, layout, model, solve, problems, values, cost, status, steps, has_data,
                   retry_steps=int(retry_steps), held_mask=held_mask, gram=gram)
    hold(sides)
    retry = np.flatnonzero((status == NOT_CONVERGED) & has_data)
    retried = len(retry)
    if retry.size:
        u_retry, result_retry, steps_retry, cost_retry, gram_retry = solve(
            layout, _unbounded(layout, second[retry]), problems.take(retry), max_steps=int(retry_steps))
        better = (result_retry == 0) | (np.isfinite(cost_retry) & (cost_retry < cost[retry]))
        pick = retry[better]
        u[pick], cost[pick], gram[pick] = u_retry[better], cost_retry[better], gram_retry[better]
        values[pick] = _values_in_model_order(layout, u_retry[better])
        sides[pick] = _near_bounds(layout, u_retry[better])
        status[pick] = np.where(result_retry[better] == 0, RETRIED, NOT_CONVERGED)
        steps[retry] += steps_retry
        hold(sides)
    status = np.where(has_data, status, NO_DATA)

    stderr = _standard_errors(layout, model, values, problems, cost, status, held_mask, sides, gram)
    dof = problems.n_values - layout.n_free
    seconds = time.perf_counter() - started
    statistics = {
        "n_problems": len(problems), "n_samples": problems.n_samples, "n_free": layout.n_free,
        "loss": problems.loss, "max_steps": int(max_steps), "retry_steps": int(retry_steps),
        "retried": retried, "held_at_bound": int(np.sum(status == AT_BOUND)),
        "steps_median": float(np.median(steps)), "steps_max": int(np.max(steps)), "seconds": seconds,
        "chunk_size": chunk_size, "devices": len(jax.devices()),
    }
    return BatchResult(model, problems.loss, model.param_names, values, stderr, status, steps, cost, dof, best,
                       statistics)


def _hold_bounds(layout: Layout, model: Model, solve, problems: Problems, values, cost, status, steps, has_data,
                 sides, retry_steps: int, held_mask: np.ndarray, gram: np.ndarray) -> None:
    """Re-solve non-converged problems whose coordinate ran off to a bound with it held there (in place).

    Every pattern of held parameters goes through the same compiled solver
    (:func:`_held`); ``held_mask`` (B, n_free) records what each AT_BOUND problem holds.
    """
    stuck = np.flatnonzero((status == NOT_CONVERGED) & has_data & np.any(sides != 0, axis=1))
    if not stuck.size:
        return
    hold = sides[stuck] != 0
    bound = np.array([[lower if side < 0 else upper for (_, _, lower, upper), side in zip(layout.free, row)]
                      for row in sides[stuck]]).reshape(hold.shape)
    held = np.where(hold, bound, 0.0)
    start = values[stuck].copy()
    columns = [model.param_names.index(name) for name, *_ in layout.free]
    start[:, columns] = np.where(hold, held, start[:, columns])
    u_p, result_p, steps_p, cost_p, gram_p = solve(layout, _unbounded(layout, start), problems.take(stuck),
                                                   max_steps=int(retry_steps), holds=(hold, held))
    ok = (result_p == 0) & (cost_p <= cost[stuck] * (1 + 1e-9) + 1e-300)
    solved = _values_in_model_order(layout, u_p[ok])
    solved[:, columns] = np.where(hold[ok], held[ok], solved[:, columns])
    members = stuck[ok]
    values[members] = solved
    cost[members] = cost_p[ok]
    status[members] = AT_BOUND
    steps[stuck] += steps_p
    held_mask[members] = hold[ok]
    gram[members] = gram_p[ok]


def _values_in_model_order(layout: Layout, u: np.ndarray) -> np.ndarray:
    params = _batched_params(layout, jnp.asarray(u))
    return np.stack([np.asarray(params[name]) * np.ones(u.shape[0]) for name in layout.model.param_names], axis=1)


@partial(jax.jit, static_argnums=0)
def _batched_params(layout: Layout, u):
    return jax.vmap(layout.params)(u)


def _standard_errors(layout, model, values, problems, cost, status, held_mask, sides, gram):
    """(B, P) standard errors from JᵀJ in natural coordinates, scaled by χ²/dof unless the loss is chi2.

    ``gram`` (B, P, P) is JᵀJ from the solver (:func:`_final_normal_matrix`);
    where it is NaN, J is evaluated again at ``values``.

    A parameter held at its bound (``held_mask``) has no standard error; the
    others' come from JᵀJ without its row and column (here: replaced by
    the identity), that is, conditional on the held value, as a fit with it fixed.
    """
    names = model.param_names
    stderr = np.full(values.shape, np.nan)
    members = np.flatnonzero(np.isin(status, (CONVERGED, RETRIED, NOT_CONVERGED, AT_BOUND)))
    if not members.size or not layout.free:
        return stderr
    jtj = gram[members]
    again = np.flatnonzero(~np.all(np.isfinite(jtj), axis=(1, 2)))
    if again.size:
        jtj[again] = _batched_normal_matrix(layout, values[members[again]], problems.take(members[again]))
    size = jtj.shape[1]
    held = np.zeros((len(members), size), bool)
    held[:, : len(layout.free)] = held_mask[members]
    off = held[:, :, None] | held[:, None, :]
    jtj = np.where(off, np.eye(size)[None], jtj)
    eigenvalues, eigenvectors = np.linalg.eigh(jtj)
    top = np.max(np.abs(eigenvalues), axis=1, keepdims=True)
    ok = eigenvalues > top * 1e-12
    inverse = np.where(ok, 1.0 / np.where(ok, eigenvalues, 1.0), 0.0)
    covariance = np.einsum("bik,bk,bjk->bij", eigenvectors, inverse, eigenvectors)
    undetermined = np.any((np.abs(eigenvectors) > 1e-8) & ~ok[:, None, :], axis=2) | held
    dof = np.maximum(problems.n_values[members] - layout.n_free, 1)  # as brdffit.fit counts it
    scale = cost[members] / dof if problems.loss != "chi2" else np.ones(len(members))
    variance = np.diagonal(covariance, axis1=1, axis2=2) * scale[:, None]
    variance = np.where(undetermined, np.nan, variance)
    coordinates = [name for name, *_ in layout.free]
    for k, name in enumerate(coordinates):
        stderr[members, names.index(name)] = np.sqrt(np.clip(variance[:, k], 0.0, None))
    if layout.weights_free:
        k0 = len(coordinates)
        for k in range(layout.n_lobes - 1):
            stderr[members, names.index(f"w_{k}")] = np.sqrt(np.clip(variance[:, k0 + k], 0.0, None))
        block = covariance[:, k0:, k0:] * scale[:, None, None]
        last = np.sqrt(np.clip(np.sum(block, axis=(1, 2)), 0.0, None))
        stderr[members, names.index(f"w_{layout.n_lobes - 1}")] = last
    # a coordinate that ran off to its bound has no standard error (as in brdffit.fit)
    for k, (name, *_) in enumerate(layout.free):
        stderr[sides[:, k] != 0, names.index(name)] = np.nan
    return stderr


def _batched_normal_matrix(layout: Layout, values: np.ndarray, problems: Problems) -> np.ndarray:
    """JᵀJ (B, P, P) in natural coordinates at parameter rows ``values``, in blocks so memory stays bounded."""
    names = layout.model.param_names
    coordinates = [name for name, *_ in layout.free]
    coordinates += [f"w_{k}" for k in range(layout.n_lobes - 1)] if layout.weights_free else []
    q = values[:, [names.index(name) for name in coordinates]]
    out = []
    for begin in range(0, len(problems), DEFAULT_BLOCK):
        part = problems.take(slice(begin, begin + DEFAULT_BLOCK))
        out.append(_over_devices(_normal_matrix_function(layout), q[begin:begin + DEFAULT_BLOCK],
                                 tuple(part.as_args())))
    return np.concatenate(out)


def _progress_bar(total: int, description: str):
    from tqdm.auto import tqdm

    return tqdm(total=total, desc=description, unit="fit", leave=False, dynamic_ncols=True)
