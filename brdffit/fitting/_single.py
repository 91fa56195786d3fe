"""``fit()``: one model fitted to one set of measurements by Levenberg–Marquardt, with honest errors.

``fit(measurements, model)`` maps every free parameter to an unbounded
coordinate (see ``brdffit.params``), starts from several roughness values
(``_starts.py``), solves the starts in one program with optimistix's
Levenberg–Marquardt (jitted, float64; one start after another, ``_solver.py``)
and keeps the best.
Uncertainties come from JᵀJ at the optimum in the user's parameters (the
delta method), scaled by the reduced χ² unless the data carry stderr.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import replace
from functools import partial
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from .._numerics import float64
from .._xla import call_stored, jit
from ..data import Measurements
from ..models import Model, get
from ..params import transform_for
from ._checks import bounds_for, check_channels, check_data, check_names, near_bound
from ._layout import Layout, jacobian_and_prediction, natural_vector, params_at, residual_function
from ._residuals import LOSSES, default_loss, metrics, padded_args, prepare, residual_vector, sample_mask
from ._result import FitError, FitResult, finite_or_none
from ._solver import (
    DEFAULT_ATOL,
    DEFAULT_RTOL,
    covariance_from_jacobian,
    default_max_steps,
    solve_batch,
    status_message,
    status_name,
)
from ._starts import SCREEN_STEPS, starting_points

# LM's stops at its step limit, which the EDM test (``_summarise``) may still call converged
STEP_LIMITS = ("max_steps_reached", "nonlinear_max_steps_reached")
# MINUIT's default: EDM < 0.002 × tolerance 0.1 × up 1 (a χ²), i.e. 0.02 σ from the minimum
EDM_TOLERANCE = 2e-4


@partial(jit, static_argnums=(0, 1, 2, 3, 4))
def _screen(layout: Layout, rtol: float, atol: float, max_steps: int, with_jacobian: bool, u0, args):
    """Every start for ``max_steps``, then the parameters at the lowest cost, in one dispatch.

    With ``with_jacobian``, also the natural-coordinate Jacobian and the prediction
    at that point: what ``_summarise`` needs when nothing ended at a bound
    (the common case), so a fit costs one round trip to the device, not four.
    """
    solutions, results, steps, costs = solve_batch(residual_function(layout), u0, args, rtol, atol, max_steps)
    best = jnp.argmin(jnp.where(jnp.isfinite(costs), costs, jnp.inf))
    params = layout.params(solutions[best])
    out = (solutions, results, steps, costs, jnp.stack([params[n] for n in layout.model.param_names]))
    if with_jacobian:
        natural = replace(layout, natural=True)
        out += jacobian_and_prediction(natural, natural_vector(natural, params), args)
    return out


def _solve(layout: Layout, u0, args, rtol: float, atol: float, max_steps: int):
    """``solve_batch`` (``_solver.py``) on the layout's residuals (through the CLI's export cache)."""
    residuals = residual_function(layout)
    return call_stored(
        lambda u, a: solve_batch(residuals, u, a, rtol, atol, max_steps),
        f"solve|{layout.cache_key()}|{rtol}|{atol}|{max_steps}",
        u0,
        args,
    )


@float64
def fit_model(
    measurements: Measurements,
    model: Model | str,
    *,
    init: Mapping[str, float] | None = None,
    fix: Mapping[str, float] | None = None,
    bounds: Mapping[str, Sequence[float]] | None = None,
    loss: str | None = None,
    multistart: int = 5,
    theta_max: float | None = None,
    retro_hole: float | None = None,
    options: Mapping[str, Any] | None = None,
    max_steps: int | None = None,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    throw: bool = True,
):
    """``brdffit.fit`` of one model (a name or a ``Model``): the ``FitResult``."""
    if not isinstance(measurements, Measurements):
        raise TypeError("measurements must be a brdffit.Measurements (see brdffit.read_csv)")
    if isinstance(model, str):
        model = get(model, channels=measurements.channels, wavelengths=measurements.wavelengths, **dict(options or {}))
    else:
        check_channels(model, measurements)
    if int(multistart) < 1:
        raise ValueError(f"multistart must be ≥ 1, not {multistart}")
    max_steps = default_max_steps(model) if max_steps is None else int(max_steps)
    if max_steps < 1:
        raise ValueError(f"max_steps must be ≥ 1, not {max_steps}")
    loss = loss or default_loss(measurements)
    if loss not in LOSSES:
        raise ValueError(f"unknown loss {loss!r}; losses: {', '.join(LOSSES)}")

    fix = {k: float(v) for k, v in check_names("fix", fix, model).items()}
    init = {k: float(v) for k, v in check_names("init", init, model).items()}
    limits = bounds_for(model, check_names("bounds", bounds, model))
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

    free = tuple(
        (spec.name, transform_for(spec, *limits[spec.name]), *limits[spec.name])
        for spec in model.param_specs
        if spec.name not in fix and spec.name not in weight_names
    )
    data = prepare(measurements, loss, sample_mask(measurements, theta_max, retro_hole))
    layout = Layout(model, free, tuple(sorted(fix.items())), bool(weight_names) and not fixed_weights, data.logarithmic)
    theta_h = measurements.half_angles
    check_data(measurements, data.used, layout.n_free, theta_h, data.n_values)

    args = jax.device_put(tuple(np.asarray(a, np.float64) for a in padded_args(data)))
    starts = starting_points(measurements, model, data, theta_h, init, fix, limits, int(multistart), args[:2])
    u0 = np.stack([layout.unbounded(s) for s in starts])
    # Every start runs for at most SCREEN_STEPS, so a start that wanders costs little.  Only the
    # best one then continues, alone, up to max_steps.
    screen = min(max_steps, SCREEN_STEPS)
    speculative = not model.is_mixture  # a mixture's lobes may be relabelled before its covariance
    screened = jax.device_get(_screen(layout, rtol, atol, screen, speculative, u0, args))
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
    if not success[best] and max_steps > screen:
        # An active bound: a coordinate running off to ±∞ is a parameter pressed against its
        # bound (kd → 0 for a metal).  Hold it exactly there and solve for the rest.
        values = {k: float(v) for k, v in params_at(layout, jnp.asarray(u_final)).items()}
        for (name, kind, lower, upper), u in zip(layout.free, u_final):
            side = near_bound(kind, float(u), lower, upper)
            if side:
                pinned[name] = side
                values[name] = lower if side == "lower" else upper
        if pinned:
            final_layout = Layout(
                model,
                tuple(e for e in layout.free if e[0] not in pinned),
                tuple(sorted({**dict(layout.fixed), **{n: values[n] for n in pinned}}.items())),
                layout.weights_free,
                layout.logarithmic,
            )
        more = _solve(
            final_layout, jnp.asarray(final_layout.unbounded(values))[None], args, rtol, atol, max_steps - screen
        )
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
    result = _summarise(
        measurements,
        model,
        loss,
        final_layout,
        data,
        args,
        u_final,
        starts[best],
        index,
        taken,
        cost,
        {
            "count": len(starts),
            "agreed": max(agreed, 1),
            "converged": int(success.sum()),
            "costs": [finite_or_none(c) for c in costs],
        },
        dict(options or {}),
        pinned,
        layout.n_free,
        evaluated,
    )
    if throw and not result.converged:
        raise FitError(
            f"{model.name}: the fit did not converge: {result.statistics['status']}: {result.statistics['message']}",
            result,
        )
    return result


def _summarise(
    measurements,
    model,
    loss,
    layout,
    data,
    args,
    u_best,
    start,
    result_index,
    steps,
    cost,
    starts,
    options,
    pinned,
    n_free,
    evaluated=None,
) -> FitResult:
    """The ``FitResult`` at ``u_best``.

    ``evaluated``: (parameter values, natural Jacobian, prediction) already
    computed at ``u_best`` with every parameter of ``layout`` free (from ``_screen``).
    """
    if evaluated is None:
        params = {k: float(v) for k, v in params_at(layout, jnp.asarray(u_best)).items()}
    else:
        params = evaluated[0]
    fixed_names = tuple(name for name, _ in layout.fixed if name not in pinned)
    at_bound = dict(pinned)
    for index, (name, kind, lower, upper) in enumerate(layout.free):
        side = near_bound(kind, float(u_best[index]), lower, upper)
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
        jac, prediction = (np.asarray(a) for a in jacobian_and_prediction(natural, jnp.asarray(q), args))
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
    converged, status = result_index == 0, status_name(result_index)
    message = status_message(result_index) or "converged"
    edm = None
    if not converged and status_name(result_index) in STEP_LIMITS and names_q:
        # LM stopped at its step limit: it may be creeping along a flat valley at its minimum (a
        # misspecified mixture does). MINUIT's test (James & Roos 1975) decides: the estimated
        # distance to the minimum, EDM = rᵀJ (JᵀJ)⁻¹ Jᵀr, the χ² a Gauss–Newton step would still gain
        # (in units of the scale of the covariance).
        y, factor, offset, slope = args[2:]
        r = np.asarray(
            residual_vector(jnp.asarray(prediction).reshape(y.shape), y, factor, offset, slope, layout.logarithmic)
        )
        gauss_newton = np.linalg.lstsq(jac, r, rcond=None)[0]
        edm = float(np.sum((jac @ gauss_newton) ** 2)) / (cost / dof if covariance_scaled else 1.0)
        if edm < EDM_TOLERANCE:
            converged, status = True, "converged_by_edm"
            message = (
                f"converged: the step limit was reached {edm:.1e} in χ² from the minimum "
                f"(estimated distance to minimum < {EDM_TOLERANCE:g}, MINUIT's criterion)"
            )
    sd = np.sqrt(np.clip(np.diag(covariance), 0.0, None)) if names_q else np.zeros(0)
    stderr = {name: None for name in params}
    for name, value in zip(names_q, sd):
        stderr[name] = float(value) if np.isfinite(value) else None

    n = max(n_values, 1)
    log_term = n * math.log(cost / n) if cost > 0 else -math.inf
    statistics = {
        "n_samples": int(data.used.sum()),
        "channels": model.channels,
        "n_values": n_values,
        "n_free": n_free,
        "dof": dof,
        "chi2": cost,
        "reduced_chi2": cost / dof,
        "aic": log_term + 2 * n_free,
        "bic": log_term + math.log(n) * n_free,
        "converged": converged,
        "status": status,
        "message": message,
        "edm": edm,
        "steps": steps,
        "covariance_scaled": covariance_scaled,
        "loss": loss,
    }
    statistics.update(metrics(np.asarray(prediction)[: len(data.used)], measurements, data.used))
    ordered = {name: params[name] for name in model.param_names}
    return FitResult(
        model,
        loss,
        ordered,
        {n: stderr[n] for n in ordered},
        covariance,
        names_q,
        fixed_names,
        derived,
        at_bound,
        statistics,
        starts,
        {k: float(v) for k, v in start.items()},
        measurements.source,
        options,
    )
