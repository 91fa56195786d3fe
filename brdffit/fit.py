"""Fitting BRDF models to measurements: Levenberg–Marquardt with honest errors.

``fit(measurements, model)`` maps every free parameter to an unbounded
coordinate (see :mod:`brdffit.params`), starts from several roughness values
(:mod:`brdffit.init`), solves all starts at once with optimistix's
Levenberg–Marquardt (jitted, vmapped, float64) and keeps the best.
Uncertainties come from JᵀJ at the optimum in the user's parameters (the
delta method), scaled by the reduced χ² unless the data carry stderr.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from dataclasses import dataclass, field, replace
from functools import lru_cache, partial
from typing import Any, Iterable, Mapping, Sequence

import jax
import jax.numpy as jnp
import numpy as np

from . import _export_cache, init as initial
from ._numerics import float64
from .data import Measurements
from .evaluate import evaluate
from .models import Model, get, names
from .params import to_bounded, to_unbounded, transform_for
from .residuals import LOSSES, default_loss, metrics, prepare, residual_vector, sample_mask
from .solver import (DEFAULT_ATOL, DEFAULT_MAX_STEPS, DEFAULT_RTOL, ConvergenceError, covariance_from_jacobian,
                     solve_batch, status_message, status_name)

CORRELATION_REPORT = 0.1
DEGENERATE = 0.95
SCREEN_STEPS = 100  # steps every start gets before the best one continues alone
MIN_SPECULAR_ANGLE = 20.0  # degrees: without a sample this close to the mirror direction, no lobe can be fitted


class FitError(ConvergenceError):
    """A fit that did not converge; ``.result`` is the :class:`FitResult` it reached."""


@dataclass(frozen=True)
class Layout:
    """How a parameter vector maps to model parameters (hashable: a jit static argument).

    ``free`` lists (name, transform, lower, upper); with ``natural=True`` every
    transform is the identity and mixture weights are w_0 … w_{K−2} with
    w_{K−1} = 1 − Σ (the coordinates of the covariance).
    """

    model: Model
    free: tuple[tuple[str, str, float, float], ...]
    fixed: tuple[tuple[str, float], ...]
    weights_free: bool
    logarithmic: bool
    natural: bool = False

    @property
    def n_lobes(self) -> int:
        return len(self.model.lobes)

    @property
    def n_free(self) -> int:
        return len(self.free) + (self.n_lobes - 1 if self.weights_free else 0)

    @property
    def weight_coordinates(self) -> tuple[str, ...]:
        return tuple(f"w_{k}" for k in range(self.n_lobes - 1)) if self.weights_free else ()

    def params(self, u) -> dict:
        out = {name: jnp.asarray(value, u.dtype) for name, value in self.fixed}
        for index, (name, kind, lower, upper) in enumerate(self.free):
            out[name] = u[index] if self.natural else to_bounded(kind, u[index], lower, upper)
        if self.weights_free:
            rest = u[len(self.free):]
            if self.natural:
                weights = jnp.concatenate([rest, 1.0 - jnp.sum(rest, keepdims=True)])
            else:
                weights = jax.nn.softmax(jnp.concatenate([jnp.zeros(1, u.dtype), rest]))
            for k in range(self.n_lobes):
                out[f"w_{k}"] = weights[k]
        return out

    def unbounded(self, values: Mapping[str, float]) -> np.ndarray:
        if self.natural:
            return np.asarray(_natural_vector(self, values, xp=np), float)
        u = [to_unbounded(kind, values[name], lower, upper) for name, kind, lower, upper in self.free]
        if self.weights_free:
            weights = np.array([max(values[f"w_{k}"], 1e-12) for k in range(self.n_lobes)])
            u += list(np.log(weights[1:] / weights[0]))
        return np.asarray(u, float)


@partial(jax.jit, static_argnums=0)
def _params(layout: Layout, u):
    return layout.params(u)


@partial(jax.jit, static_argnums=0)
def _jacobian_and_prediction(layout: Layout, q, args):
    """∂r/∂q in natural coordinates and the model's prediction at q, in one call."""
    prediction = layout.model.brdf(layout.params(q), args[0], args[1])
    return jax.jacfwd(_residuals)(q, args, layout), prediction


def _natural_vector(layout: Layout, params: Mapping, xp=jnp):
    """The natural coordinates (:attr:`Layout.natural`) of the parameter values: the free parameters, then
    w_0 … w_{K−2} (jax-traceable; ``xp=np`` for floats)."""
    entries = [params[name] for name, *_ in layout.free]
    entries += [params[f"w_{k}"] for k in range(layout.n_lobes - 1)] if layout.weights_free else []
    return xp.stack(entries) if entries else xp.zeros(0)


@partial(jax.jit, static_argnums=(0, 1, 2, 3, 4))
def _screen(layout: Layout, rtol: float, atol: float, max_steps: int, with_jacobian: bool, u0, args):
    """Every start for ``max_steps``, then the parameters at the lowest cost, in one dispatch.

    With ``with_jacobian``, also the natural-coordinate Jacobian and the prediction
    at that point: what :func:`_summarise` needs when nothing ended at a bound
    (the common case), so a fit costs one round trip to the device, not four.
    """
    solutions, results, steps, costs = solve_batch(residual_function(layout), u0, args, rtol, atol, max_steps)
    best = jnp.argmin(jnp.where(jnp.isfinite(costs), costs, jnp.inf))
    params = layout.params(solutions[best])
    out = (solutions, results, steps, costs, jnp.stack([params[n] for n in layout.model.param_names]))
    if with_jacobian:
        natural = replace(layout, natural=True)
        out += _jacobian_and_prediction(natural, _natural_vector(natural, params), args)
    return out


def _residuals(u, args, layout: Layout):
    return residuals_at(layout.params(u), args, layout)


def residuals_at(params, args, layout: Layout):
    """The residual vector at model parameter values ``params`` (jax-traceable; ``args`` as ``as_args()``)."""
    wi, wo, y, factor, offset, slope = args
    prediction = layout.model.brdf_for_fitting(params, wi, wo).reshape(y.shape)
    return residual_vector(prediction, y, factor, offset, slope, layout.logarithmic)


def layout_key(layout: Layout) -> str:
    """A description of a layout that is the same in every process (its repr holds function addresses)."""
    model = layout.model
    return (f"{model.name}|{model.channels}|{model.options}|{layout.free}|{layout.fixed}|{layout.weights_free}|"
            f"{layout.logarithmic}|{layout.natural}")


def _solve(layout: Layout, u0, args, rtol: float, atol: float, max_steps: int):
    """:func:`brdffit.solver.solve_batch` on the layout's residuals (through the CLI's export cache)."""
    residuals = residual_function(layout)
    return _export_cache.call(lambda u, a: solve_batch(residuals, u, a, rtol, atol, max_steps),
                              f"solve|{layout_key(layout)}|{rtol}|{atol}|{max_steps}", u0, args)


@lru_cache(maxsize=512)
def residual_function(layout: Layout):
    """The residual function of a layout; cached so jit sees one object per layout."""
    return partial(_residuals, layout=layout)


# -- the result -------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class FitResult:
    """An immutable fit: values, standard errors, covariance, statistics, solver status."""

    model: Model
    loss: str
    values: dict[str, float]
    stderr: dict[str, float | None]
    covariance: np.ndarray
    covariance_names: tuple[str, ...]
    fixed: tuple[str, ...]
    derived: tuple[str, ...]
    at_bound: dict[str, str]
    statistics: dict[str, Any]
    starts: dict[str, Any]
    init: dict[str, float]
    source: str | None = None
    options: dict[str, Any] = field(default_factory=dict)

    @property
    def converged(self) -> bool:
        return bool(self.statistics["converged"])

    @property
    def correlations(self) -> dict[tuple[str, str], float]:
        """Correlation coefficients of every pair of estimated parameters."""
        sd = np.sqrt(np.diag(self.covariance))
        out = {}
        for i, a in enumerate(self.covariance_names):
            for j in range(i + 1, len(self.covariance_names)):
                if np.isfinite(sd[i]) and np.isfinite(sd[j]) and sd[i] > 0 and sd[j] > 0:
                    out[(a, self.covariance_names[j])] = float(self.covariance[i, j] / (sd[i] * sd[j]))
        return out

    @property
    def degenerate_pairs(self) -> list[tuple[str, str, float]]:
        return [(a, b, c) for (a, b), c in self.correlations.items()
                if abs(c) > DEGENERATE and a not in self.derived and b not in self.derived]

    def predict(self, theta_i, phi_i, theta_o, phi_o) -> np.ndarray:
        """The fitted BRDF (1/sr) at angles in degrees."""
        return evaluate(self.model, self.values, theta_i, phi_i, theta_o, phi_o)

    def warnings(self) -> list[str]:
        notes = []
        if not self.converged:
            notes.append(f"not converged: {self.statistics['status']}: {self.statistics['message']}")
        for name, side in self.at_bound.items():
            notes.append(f"{name} is at its {side} bound: no standard error (the data push it out of range)")
        for a, b, c in self.degenerate_pairs:
            notes.append(f"{a} and {b} are nearly degenerate (correlation {c:+.3f}): their ± are not separately "
                         "meaningful")
        for name, value in self.stderr.items():
            if value is None and name not in self.fixed and name not in self.at_bound and name in self.covariance_names:
                notes.append(f"{name} is not determined by the data (singular JᵀJ)")
        if self.starts["converged"] and self.starts["agreed"] < min(2, self.starts["count"]):
            notes.append("only one start reached the best minimum: try --multistart with more starts")
        return notes

    def report(self, min_correlation: float = CORRELATION_REPORT) -> str:
        """A text report in the style of lmfit's ``fit_report``."""
        s = self.statistics
        scaled = "scaled by reduced χ² (no stderr)" if s["covariance_scaled"] else "from stderr (not scaled)"
        lines = [
            "[[Fit Statistics]]",
            f"    # model              = {self.model.name}" + (f" {self.options}" if self.options else ""),
            f"    # fitting method     = Levenberg–Marquardt (optimistix), loss '{self.loss}'",
            f"    # data file          = {self.source or '(in memory)'}",
            f"    # steps              = {s['steps']}",
            f"    # data points        = {s['n_values']} ({s['n_samples']} samples × {s['channels']} channel(s))",
            f"    # variables          = {s['n_free']}",
            f"    chi-square         = {s['chi2']:.6g}",
            f"    reduced chi-square = {s['reduced_chi2']:.6g}",
            f"    Akaike info crit   = {s['aic']:.6g}",
            f"    Bayesian info crit = {s['bic']:.6g}",
            f"    rmse               = {s['rmse']:.6g} 1/sr",
            f"    status             = {s['status']}",
            f"    starts             = {self.starts['count']} ({self.starts['agreed']} reached the best minimum; "
            f"{self.starts['converged']} settled within the {SCREEN_STEPS} screening steps)",
            f"    uncertainties      = JᵀJ at the optimum, {scaled}",
            "[[Variables]]",
        ]
        width = max(len(n) for n in self.values) + 1
        for name, value in self.values.items():
            label = f"    {name + ':':<{width}} {value:<12.6g}"
            error = self.stderr.get(name)
            if name in self.fixed:
                lines.append(f"{label} (fixed)")
            elif name in self.at_bound:
                lines.append(f"{label} (at {self.at_bound[name]} bound)")
            elif error is None:
                lines.append(f"{label} +/- ? (undetermined)")
            else:
                relative = f"({abs(error / value) * 100:.2f}%)" if value else ""
                derived = " (derived: 1 − Σ other weights)" if name in self.derived else ""
                lines.append(f"{label} +/- {error:<10.4g} {relative} (init = {self.init.get(name, value):.4g})"
                             f"{derived}")
        # the derived weight's correlations restate Σ w = 1: leave them out
        pairs = sorted(((abs(c), a, b, c) for (a, b), c in self.correlations.items()
                        if abs(c) > min_correlation and a not in self.derived and b not in self.derived), reverse=True)
        lines.append(f"[[Correlations]] (unreported correlations are < {min_correlation:.3f})")
        lines += [f"    C({a}, {b}) = {c:+.4f}" for _, a, b, c in pairs] or ["    (none)"]
        notes = self.warnings()
        if notes:
            lines.append("[[Warnings]]")
            lines += [f"    {note}" for note in notes]
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.report()

    def to_dict(self) -> dict[str, Any]:
        """The JSON form: model, params (value, stderr), statistics, correlations and more."""
        params = {}
        for name, value in self.values.items():
            entry = {"value": value, "stderr": self.stderr.get(name)}
            if name in self.fixed:
                entry["fixed"] = True
            if name in self.at_bound:
                entry["at_bound"] = self.at_bound[name]
            if name in self.derived:
                entry["derived"] = True
            entry["init"] = self.init.get(name, value)
            params[name] = entry
        return {
            "model": self.model.name,
            "options": self.options,
            "channels": self.model.channels,
            "loss": self.loss,
            "source": self.source,
            "params": params,
            "statistics": self.statistics,
            "correlations": {f"{a},{b}": c for (a, b), c in self.correlations.items()},
            "covariance": {"names": list(self.covariance_names),
                           "matrix": [[_finite(v) for v in row] for row in self.covariance]},
            "starts": self.starts,
            "warnings": self.warnings(),
        }


def _finite(value):
    return float(value) if np.isfinite(value) else None


# -- validation -----------------------------------------------------------------------

def _check_names(kind: str, mapping: Mapping[str, Any] | None, model: Model) -> dict:
    mapping = dict(mapping or {})
    unknown = [name for name in mapping if name not in model.param_names]
    if unknown:
        raise ValueError(f"{kind}: unknown parameter(s) {', '.join(unknown)} for model {model.name}; "
                         f"its parameters are {', '.join(model.param_names)}")
    return mapping


def _bounds_for(model: Model, bounds: Mapping[str, Sequence[float]]) -> dict[str, tuple[float, float]]:
    out = {}
    for spec in model.param_specs:
        lower, upper = spec.lower, spec.upper
        if spec.name in bounds:
            try:
                user_lower, user_upper = (float(b) for b in bounds[spec.name])
            except (TypeError, ValueError):
                raise ValueError(f"bounds for {spec.name} must be a pair (lower, upper)") from None
            if not user_lower < user_upper:
                raise ValueError(f"bounds for {spec.name}: lower {user_lower:g} must be below upper {user_upper:g}")
            if user_lower < lower or user_upper > upper:
                raise ValueError(f"bounds for {spec.name} [{user_lower:g}, {user_upper:g}] leave the model's range "
                                 f"{spec.bounds_text}")
            lower, upper = user_lower, user_upper
        out[spec.name] = (lower, upper)
    return out


def _check_data(measurements: Measurements, used: np.ndarray, n_free: int, theta_h: np.ndarray,
                n_values: int) -> None:
    where = measurements.source or "measurements"
    if n_values <= n_free:
        raise ValueError(f"{where}: {int(used.sum())} usable samples ({n_values} weighted values) for {n_free} free "
                         "parameters: need more samples than parameters (check the masks theta_max / retro_hole)")
    y = measurements.values.reshape(len(measurements), -1)[used]
    if not np.any(y != 0):
        raise ValueError(f"{where}: all usable values are zero: nothing to fit")
    closest = float(np.rad2deg(theta_h[used].min()))
    if closest > MIN_SPECULAR_ANGLE:
        raise ValueError(f"{where}: no specular samples: the smallest half-angle θh is {closest:.1f}° "
                         f"(> {MIN_SPECULAR_ANGLE:g}°), so no specular lobe can be fitted")


def _near_bound(kind: str, u: float) -> str | None:
    if kind in ("logit", "log_logit"):
        return "lower" if u < -14.0 else "upper" if u > 14.0 else None
    if kind in ("log", "shifted_log"):
        return "lower" if u < math.log(1e-8) else None
    return None


# -- fitting -------------------------------------------------------------------------------

@float64
def fit(measurements: Measurements, model: Model | str | Sequence[str], *, init: Mapping[str, float] | None = None,
        fix: Mapping[str, float] | None = None, bounds: Mapping[str, Sequence[float]] | None = None,
        loss: str | None = None, multistart: int = 5, theta_max: float | None = None,
        retro_hole: float | None = None, options: Mapping[str, Any] | None = None,
        max_steps: int = DEFAULT_MAX_STEPS, rtol: float = DEFAULT_RTOL, atol: float = DEFAULT_ATOL,
        throw: bool = True):
    """Fit ``model`` to ``measurements`` by Levenberg–Marquardt; return a :class:`FitResult`.

    ``model`` is a name (``"beckmann"``, ``"ggx+blinn_phong"``), a :class:`Model`,
    a list of names, or ``"all"`` (every registered single-lobe model); the
    last two return a :class:`Comparison`.

    - ``init``: starting values (added to the multistart set; others are read from the data).
    - ``fix``: parameters held at given values, e.g. ``{"f0": 0.04}``.
    - ``bounds``: narrower bounds, e.g. ``{"sigma": (0.05, 0.5)}``.
    - ``loss``: a residual form of :data:`brdffit.residuals.LOSSES` (default chi2 with stderr, else log).
    - ``multistart``: number of roughness starts (factor-2 grid around the width read from the data).
    - ``theta_max`` / ``retro_hole``: masks in degrees; per-sample ``weight`` is always applied.
    - ``options``: model options (``masking="correlated"``, ``thread_phi``).
    - ``throw``: raise :class:`FitError` when the solver does not converge (else inspect ``.converged``).
    """
    if isinstance(model, str) and model == "all":
        return compare(measurements, names(), init=init, fix=fix, bounds=bounds, loss=loss, multistart=multistart,
                       theta_max=theta_max, retro_hole=retro_hole, options=options, max_steps=max_steps,
                       rtol=rtol, atol=atol)
    if isinstance(model, (list, tuple)):
        return compare(measurements, model, init=init, fix=fix, bounds=bounds, loss=loss, multistart=multistart,
                       theta_max=theta_max, retro_hole=retro_hole, options=options, max_steps=max_steps,
                       rtol=rtol, atol=atol)
    if not isinstance(measurements, Measurements):
        raise TypeError("measurements must be a brdffit.Measurements (see brdffit.read_csv)")
    if isinstance(model, str):
        model = get(model, channels=measurements.channels, **dict(options or {}))
    elif model.channels != measurements.channels:
        raise ValueError(f"model has {model.channels} channel(s), the data {measurements.channels}")
    if int(multistart) < 1:
        raise ValueError(f"multistart must be ≥ 1, not {multistart}")
    loss = loss or default_loss(measurements)
    if loss not in LOSSES:
        raise ValueError(f"unknown loss {loss!r}; losses: {', '.join(LOSSES)}")

    fix = {k: float(v) for k, v in _check_names("fix", fix, model).items()}
    init = {k: float(v) for k, v in _check_names("init", init, model).items()}
    limits = _bounds_for(model, _check_names("bounds", bounds, model))
    for name, value in fix.items():
        model.spec[name].check(value)
    weight_names = [f"w_{k}" for k in range(len(model.lobes))] if model.is_mixture else []
    fixed_weights = [w for w in weight_names if w in fix]
    if fixed_weights and len(model.lobes) == 2 and len(fixed_weights) == 1:
        other = weight_names[1 - weight_names.index(fixed_weights[0])]
        fix[other] = 1.0 - fix[fixed_weights[0]]
    elif fixed_weights and len(fixed_weights) != len(weight_names):
        raise ValueError("fix all mixture weights or none")
    if fixed_weights and abs(sum(fix[w] for w in weight_names) - 1.0) > 1e-9:
        raise ValueError("fixed mixture weights must sum to 1")

    free = tuple((spec.name, transform_for(spec, *limits[spec.name]), *limits[spec.name])
                 for spec in model.param_specs if spec.name not in fix and spec.name not in weight_names)
    data = prepare(measurements, loss, sample_mask(measurements, theta_max, retro_hole))
    layout = Layout(model, free, tuple(sorted(fix.items())), bool(weight_names) and not fixed_weights,
                    data.logarithmic)
    theta_h = measurements.half_angles
    _check_data(measurements, data.used, layout.n_free, theta_h, data.n_values)

    args = jax.device_put(tuple(np.asarray(a, np.float64) for a in data.as_args()))
    starts = _starts(measurements, model, data, theta_h, init, fix, limits, int(multistart), args[:2])
    u0 = np.stack([layout.unbounded(s) for s in starts])
    # All starts run together for at most SCREEN_STEPS: a vmapped while_loop runs as long as its
    # slowest member, so a start that wanders must not hold the others.  Only the best one then
    # continues, alone, up to max_steps.
    screen = min(int(max_steps), SCREEN_STEPS)
    speculative = not model.is_mixture  # a mixture's lobes may be relabelled before its covariance
    screened = jax.device_get(_export_cache.call(
        partial(_screen, layout, rtol, atol, screen, speculative),
        f"screen|{layout_key(layout)}|{rtol}|{atol}|{screen}|{speculative}", u0, args))
    solutions, results, steps, costs, best_values = screened[:5]
    finite = np.isfinite(costs)
    if not finite.any():
        raise ValueError(f"{measurements.source or 'measurements'}: the model is not finite at any start")
    success = (results == 0) & finite
    # the lowest cost wins; if it is still moving after the screen, it continues below
    best = int(np.flatnonzero(finite)[np.argmin(costs[finite])])
    final_layout, u_final = layout, solutions[best]
    index, taken, cost = int(results[best]), int(steps[best]), float(costs[best])
    pinned: dict[str, str] = {}
    if not success[best] and int(max_steps) > screen:
        # An active bound: a coordinate running off to ±∞ is a parameter pressed against its
        # bound (kd → 0 for a metal).  Hold it exactly there and solve for the rest.
        values = {k: float(v) for k, v in _params(layout, jnp.asarray(u_final)).items()}
        for (name, kind, lower, upper), u in zip(layout.free, u_final):
            side = _near_bound(kind, float(u))
            if side:
                pinned[name] = side
                values[name] = lower if side == "lower" else upper
        if pinned:
            final_layout = Layout(model, tuple(e for e in layout.free if e[0] not in pinned),
                                  tuple(sorted({**dict(layout.fixed), **{n: values[n] for n in pinned}}.items())),
                                  layout.weights_free, layout.logarithmic)
        more = _solve(final_layout, jnp.asarray(final_layout.unbounded(values))[None], args, rtol, atol,
                      int(max_steps) - screen)
        u_final = np.asarray(more[0])[0]
        index, taken, cost = int(np.asarray(more[1])[0]), taken + int(np.asarray(more[2])[0]), float(more[3][0])
        settled = np.flatnonzero(success)
        if index != 0 and settled.size and costs[settled].min() <= cost * (1 + 1e-6):
            # it never settled, but a start that converged reached the same cost: report that one
            pinned, final_layout = {}, layout
            best = int(settled[np.argmin(costs[settled])])
            u_final, index, taken, cost = solutions[best], 0, int(steps[best]), float(costs[best])
    reference = min(cost, float(costs[best]))  # the screen's costs, against the best the screen saw
    agreed = int(np.sum(finite & (costs <= reference * (1 + 1e-6) + 1e-300)))
    # the screen's Jacobian is at its lowest-cost start: usable when that start is the answer
    at_screen_best = speculative and final_layout is layout and np.array_equal(u_final, solutions[best])
    evaluated = (dict(zip(model.param_names, best_values.tolist())), *screened[5:]) if at_screen_best else None
    result = _summarise(measurements, model, loss, final_layout, data, args, u_final, starts[best], index, taken,
                        cost, {"count": len(starts), "agreed": max(agreed, 1), "converged": int(success.sum()),
                               "costs": [_finite(c) for c in costs]}, dict(options or {}), pinned, layout.n_free,
                        evaluated)
    if throw and not result.converged:
        raise FitError(f"{model.name}: the fit did not converge: {result.statistics['status']}: "
                       f"{result.statistics['message']}", result)
    return result


def _starts(measurements, model, data, theta_h, init, fix, limits, count, directions) -> list[dict[str, float]]:
    """Starting points: a roughness grid with linear amplitudes, the user's init, the fixed values.

    ``directions``: (ωi, ωo), already on the device.
    """
    sigma = initial.beckmann_width(measurements, data.used, theta_h)
    shapes = initial.starting_shapes(model, sigma, count)
    wi, wo = directions
    starts = []
    for shape in shapes:
        shape = {k: fix.get(k, v) for k, v in shape.items()}
        lobes = initial.lobe_values(model, shape, wi, wo)
        starts.append(initial.linear_amplitudes(model, shape, lobes, data))
    if init:
        starts = ([dict(starts[0], **init)] + starts)[: max(count, 1)] if count > 1 else [dict(starts[0], **init)]
    out = []
    for start in starts:
        values = {**model.defaults(), **start, **fix}
        for name, (lower, upper) in limits.items():
            span = (upper - lower) if np.isfinite(upper) else max(abs(values[name]), 1.0)
            values[name] = float(np.clip(values[name], lower + 1e-7 * span, upper - 1e-7 * span))
        out.append(values)
    return out


def _summarise(measurements, model, loss, layout, data, args, u_best, start, result_index, steps, cost, starts,
               options, pinned, n_free, evaluated=None) -> FitResult:
    """The :class:`FitResult` at ``u_best``.

    ``evaluated``: (parameter values, natural Jacobian, prediction) already
    computed at ``u_best`` with every parameter of ``layout`` free (from :func:`_screen`).
    """
    if evaluated is None:
        params = {k: float(v) for k, v in _params(layout, jnp.asarray(u_best)).items()}
    else:
        params = evaluated[0]
    fixed_names = tuple(name for name, _ in layout.fixed if name not in pinned)
    at_bound = dict(pinned)
    for index, (name, kind, _, _) in enumerate(layout.free):
        side = _near_bound(kind, float(u_best[index]))
        if side:
            at_bound[name] = side
    if layout.weights_free:
        for k in range(layout.n_lobes):
            if params[f"w_{k}"] < 1e-6:
                at_bound[f"w_{k}"] = "lower"
    shape_fixed = any(name not in ("kd", "ks") and not name.startswith(("kd_", "ks_")) for name in fixed_names)
    if model.is_mixture and not shape_fixed and not at_bound:
        params = model.canonical(params)
        start = model.canonical({**params, **start})  # the init column follows the relabelled lobes

    # covariance in the user's parameters: J of the residuals in natural coordinates
    weights_natural = layout.weights_free and not any(n.startswith("w_") for n in at_bound)
    natural_free = tuple(entry for entry in layout.free if entry[0] not in at_bound)
    natural_fixed = dict(layout.fixed)
    natural_fixed.update({n: params[n] for n in at_bound if not n.startswith("w_")})
    if layout.weights_free and not weights_natural:  # a weight at its bound: hold the weights
        natural_fixed.update({f"w_{k}": params[f"w_{k}"] for k in range(layout.n_lobes)})
    natural_fixed = tuple(sorted(natural_fixed.items()))
    natural = Layout(model, natural_free, natural_fixed, weights_natural, layout.logarithmic, natural=True)
    q = natural.unbounded(params)
    names_q = tuple(entry[0] for entry in natural_free) + natural.weight_coordinates
    n_values = data.n_values
    dof = n_values - n_free
    covariance_scaled = loss != "chi2"
    if evaluated is not None and not at_bound:
        jac, prediction = evaluated[1:]
    else:
        jac, prediction = (np.asarray(a) for a in _export_cache.call(
            partial(_jacobian_and_prediction, natural), f"jacobian|{layout_key(natural)}", jnp.asarray(q), args))
    if names_q:
        covariance = covariance_from_jacobian(jac, cost / dof if covariance_scaled else 1.0)
    else:
        covariance = np.zeros((0, 0))
    derived = ()
    if weights_natural:  # w_{K-1} = 1 − Σ others: var = 1ᵀ C 1 over the weight block
        k = len(natural_free)
        block = np.zeros(len(names_q))
        block[k:] = -1.0
        extended = np.zeros((len(names_q) + 1, len(names_q) + 1))
        extended[:-1, :-1] = covariance
        extended[-1, :-1] = extended[:-1, -1] = covariance @ block
        extended[-1, -1] = block @ covariance @ block
        covariance = extended
        derived = (f"w_{layout.n_lobes - 1}",)
        names_q = names_q + derived
    sd = np.sqrt(np.clip(np.diag(covariance), 0.0, None)) if names_q else np.zeros(0)
    stderr = {name: None for name in params}
    for name, value in zip(names_q, sd):
        stderr[name] = float(value) if np.isfinite(value) else None

    n = max(n_values, 1)
    log_term = n * math.log(cost / n) if cost > 0 else -math.inf
    statistics = {
        "n_samples": int(data.used.sum()), "channels": model.channels, "n_values": n_values,
        "n_free": n_free, "dof": dof, "chi2": cost, "reduced_chi2": cost / dof,
        "aic": log_term + 2 * n_free, "bic": log_term + math.log(n) * n_free,
        "converged": result_index == 0, "status": status_name(result_index),
        "message": status_message(result_index) or "converged", "steps": steps,
        "covariance_scaled": covariance_scaled, "loss": loss,
    }
    statistics.update(metrics(prediction, measurements, data.used))
    ordered = {name: params[name] for name in model.param_names}
    return FitResult(model, loss, ordered, {n: stderr[n] for n in ordered}, covariance, names_q, fixed_names, derived,
                     at_bound, statistics, starts, {k: float(v) for k, v in start.items()}, measurements.source,
                     options)


# -- model comparison ------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class Comparison:
    """Several models fitted to one file, ranked by AIC (BIC and reduced χ² beside it)."""

    results: dict[str, FitResult]
    errors: dict[str, str]

    @property
    def ranking(self) -> list[FitResult]:
        return sorted(self.results.values(), key=lambda r: (not r.converged, r.statistics["aic"]))

    @property
    def best(self) -> FitResult:
        return self.ranking[0]

    def table(self) -> str:
        ranked = self.ranking
        best_aic = ranked[0].statistics["aic"] if ranked else 0.0
        lines = [f"{'rank':<5}{'model':<22}{'k':>3}{'reduced χ²':>14}{'AIC':>14}{'ΔAIC':>10}{'BIC':>14}"
                 f"{'rmse':>12}  status"]
        for rank, r in enumerate(ranked, 1):
            s = r.statistics
            lines.append(f"{rank:<5}{r.model.name:<22}{s['n_free']:>3}{s['reduced_chi2']:>14.5g}{s['aic']:>14.6g}"
                         f"{s['aic'] - best_aic:>10.4g}{s['bic']:>14.6g}{s['rmse']:>12.4g}  {s['status']}")
        for name, message in self.errors.items():
            lines.append(f"{'-':<5}{name:<22} failed: {message}")
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        return {"ranking": [{"model": r.model.name, "aic": r.statistics["aic"], "bic": r.statistics["bic"],
                             "reduced_chi2": r.statistics["reduced_chi2"], "converged": r.converged}
                            for r in self.ranking],
                "fits": {r.model.name: r.to_dict() for r in self.ranking}, "errors": self.errors}


def _fit_for_comparison(measurements: Measurements, name: str, kwargs: dict, cache_dir: str | None = None):
    """Fit one model of a comparison: (name, FitResult or None, error text or None, seconds)."""
    if cache_dir:  # a worker process: use the parent's persistent compilation cache
        jax.config.update("jax_compilation_cache_dir", cache_dir)
        jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
        jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.2)
        _export_cache.enable(Path(cache_dir) / "exports")
    options = dict(kwargs.get("options") or {})
    model = get(name, channels=measurements.channels,
                **{k: v for k, v in options.items() if any(k in dict(lobe.options) for lobe in get(name).lobes)})
    own = {key: {k: v for k, v in dict(kwargs.get(key) or {}).items() if k in model.param_names}
           for key in ("fix", "init", "bounds")}
    started = time.perf_counter()
    try:
        result = fit(measurements, model, **{**kwargs, **own, "options": None}, throw=False)
        return model.name, result, None, time.perf_counter() - started
    except Exception as error:  # one model's failure is a row of the comparison, not the end of it
        return model.name, None, f"{type(error).__name__}: {error}" if not isinstance(error, ValueError) \
            else str(error), time.perf_counter() - started


def _check_comparison_names(measurements, models, kwargs) -> None:
    """A name in fix/init/bounds/options that no compared model has is an error, not silently dropped."""
    known = set()
    options = set()
    for name in models:
        model = get(name, channels=measurements.channels)
        known |= set(model.param_names)
        options |= {key for lobe in model.lobes for key, _ in lobe.options}
    for key in ("fix", "init", "bounds"):
        unknown = sorted(set(dict(kwargs.get(key) or {})) - known)
        if unknown:
            raise ValueError(f"{key}: unknown parameter(s) {', '.join(unknown)} for the models compared "
                             f"({', '.join(models)})")
    unknown = sorted(set(dict(kwargs.get("options") or {})) - options)
    if unknown:
        raise ValueError(f"option(s) {', '.join(unknown)} apply to none of the models compared")


def compare(measurements: Measurements, models: Iterable[str], *, progress=None, workers: int = 1,
            **kwargs) -> Comparison:
    """Fit each model (same loss and masks) and rank them; failures are listed, not raised.

    ``progress``, if given, is called with a line of text after each model.
    ``workers`` > 1 fits models in that many processes (compilation, not
    solving, dominates a comparison and is single-threaded).  Processes are
    spawned, so a script that uses ``workers`` needs an
    ``if __name__ == "__main__":`` guard; the CLI uses two.
    """
    models = list(models)
    _check_comparison_names(measurements, models, kwargs)
    results, errors = {}, {}

    def record(outcome):
        name, result, error, seconds = outcome
        if result is not None:
            results[name] = result
            text = f"reduced χ² {result.statistics['reduced_chi2']:.4g}"
        else:
            errors[name] = error
            text = f"failed: {error}"
        if progress:
            progress(f"  [{len(results) + len(errors)}/{len(models)}] {name:<20} {text} ({seconds:.1f} s)")

    if workers > 1 and len(models) > 1:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        cache_dir = jax.config.jax_compilation_cache_dir
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(min(workers, len(models)), mp_context=context) as pool:
            # mixtures compile longest: start them first so the pool stays balanced
            order = sorted(models, key=lambda name: -name.count("+"))
            futures = {name: pool.submit(_fit_for_comparison, measurements, name, kwargs, cache_dir)
                       for name in order}
            for name in models:
                record(futures[name].result())
    else:
        for name in models:
            record(_fit_for_comparison(measurements, name, kwargs))
    if not results:
        raise ValueError("no model could be fitted: " + "; ".join(f"{k}: {v}" for k, v in errors.items()))
    return Comparison(results, errors)
