"""Is a fitted material physical?  Energy, reciprocity and positivity of f_r, for a fit and a posterior.

- **Energy**: the directional albedo ρ(ωi) = ∫ f_r(ωi, ωo) cos θo dωo at a
  grid of incidences, by ``brdffit.directional_albedo``'s quadrature over the
  half vector (it resolves narrow lobes), compiled once for any number of
  parameter sets.  A passive surface has ρ ≤ 1 at
  every incidence; a fit above 1 is flagged, naming the incidence.  For a
  posterior, the probability that the largest ρ exceeds 1, over draws.
- **Reciprocity**, f_r(ωi, ωo) = f_r(ωo, ωi): exact by construction for the
  models whose lobes are reciprocal (``Model.reciprocal``); measured for the
  others as the largest |f(ωi, ωo) − f(ωo, ωi)| over direction pairs drawn
  uniformly on the hemisphere, relative to the largest f there.
- **Positivity**: the smallest f_r over the same pairs.

Every number is computed with the model's own evaluation, so this checks the
fitted parameters, not the formulas (those are tested against closed forms).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from .._quadrature import albedo_quadrature

INCIDENCES = (0.0, 15.0, 30.0, 45.0, 60.0, 75.0, 85.0)  # degrees
PAIRS = 4096  # direction pairs for reciprocity and positivity
ALBEDO_LIMIT = 1.0


def _pairs(count: int, seed: int):
    rng = np.random.default_rng(seed)

    def uniform(n):  # uniform on the hemisphere: cos θ uniform in (0, 1]
        return np.degrees(np.arccos(rng.uniform(1e-6, 1.0, n))), rng.uniform(0.0, 360.0, n)

    (theta_i, phi_i), (theta_o, phi_o) = uniform(count), uniform(count)
    return theta_i, phi_i, theta_o, phi_o


def physical_validity(model, params: Mapping[str, float], *, theta_i=INCIDENCES, seed: int = 0) -> dict[str, Any]:
    """Energy, reciprocity and positivity of ``model`` at ``params`` (module docstring), as plain JSON types."""
    from .._evaluate import evaluate_draws

    theta_i = np.asarray(theta_i, float)
    one = {name: np.array([float(value)]) for name, value in model.validate(model.complete(dict(params))).items()}
    # every direction pair of the check in one evaluation: the albedo's quadrature nodes at each
    # incidence, then the random pairs forward and backward
    nodes = _albedo_nodes(theta_i)
    angles = _pairs(PAIRS, seed)
    pairs = [(np.full(len(t_o), t), np.zeros(len(t_o)), t_o, p_o) for t, (t_o, p_o, _) in zip(theta_i, nodes)]
    pairs += [angles, (angles[2], angles[3], angles[0], angles[1])]
    values = evaluate_draws(model, one, *(np.concatenate(column) for column in zip(*pairs)))[0]
    values = values.reshape(len(values), -1)
    blocks = np.split(values, np.cumsum([len(p[0]) for p in pairs])[:-1])
    peak = np.array([_brightest_albedo(block, weight) for block, (_, _, weight) in zip(blocks, nodes)])
    worst = int(np.argmax(peak))
    forward, backward = blocks[-2], blocks[-1]
    scale = max(float(np.max(np.abs(forward))), 1e-300)
    return {
        "albedo": {
            "theta_i": theta_i.tolist(),
            "max_over_channels": peak.tolist(),
            "max": float(peak[worst]),
            "at_theta_i": float(theta_i[worst]),
            "exceeds_one": bool(peak[worst] > ALBEDO_LIMIT),
        },
        "reciprocity": {
            "exact": bool(model.reciprocal),
            "max_relative_asymmetry": float(np.max(np.abs(forward - backward)) / scale),
        },
        "nonnegative": {"min_value": float(min(forward.min(), backward.min())), "ok": bool(forward.min() >= 0.0)},
        "pairs": PAIRS,
    }


def validity_warnings(validity: Mapping[str, Any]) -> list[str]:
    """Sentences for what is not physical in ``physical_validity``'s result."""
    notes = []
    albedo = validity["albedo"]
    if albedo["exceeds_one"]:
        notes.append(
            f"directional albedo {albedo['max']:.3f} > 1 at θi = {albedo['at_theta_i']:g}°: the fitted material "
            "reflects more light than it receives there (it does not conserve energy)"
        )
    if not validity["nonnegative"]["ok"]:
        notes.append(f"f_r takes negative values (down to {validity['nonnegative']['min_value']:.3g} 1/sr)")
    reciprocity = validity["reciprocity"]
    if not reciprocity["exact"] and reciprocity["max_relative_asymmetry"] > 1e-3:
        notes.append(
            f"f_r is not reciprocal: |f(ωi, ωo) − f(ωo, ωi)| reaches {reciprocity['max_relative_asymmetry']:.2%} "
            "of the largest f (the model's lobe is not reciprocal)"
        )
    return notes


def validity_text(validity: Mapping[str, Any]) -> str:
    """The ``[[Physical validity]]`` section of a fit report."""
    albedo = validity["albedo"]
    row = ", ".join(f"{t:g}°: {a:.3f}" for t, a in zip(albedo["theta_i"], albedo["max_over_channels"]))
    reciprocity = validity["reciprocity"]
    lines = [
        "[[Physical validity]]",
        f"    directional albedo = {row}",
        f"    max albedo         = {albedo['max']:.4f} at θi = {albedo['at_theta_i']:g}°"
        + ("  (> 1: not energy conserving)" if albedo["exceeds_one"] else "  (≤ 1)"),
        "    reciprocity        = "
        + (
            "exact (reciprocal lobes)"
            if reciprocity["exact"]
            else f"max asymmetry {reciprocity['max_relative_asymmetry']:.2e} of the largest f"
        ),
        f"    f_r ≥ 0            = {'yes' if validity['nonnegative']['ok'] else 'NO'} "
        f"(min {validity['nonnegative']['min_value']:.3g} 1/sr over {validity['pairs']} direction pairs)",
    ]
    return "\n".join(lines)


def _albedo_nodes(theta_i, n_theta: int = 256, n_phi: int = 128):
    """Per incidence θi (degrees, φi = 0): the outgoing (θo, φo), in degrees, of the albedo quadrature and weights.

    The quadrature of ``brdffit.directional_albedo`` (``brdffit._quadrature.albedo_quadrature``):
    ρ(θi) = Σ weight · f_r, with weight 0 below the horizon.
    """
    out = []
    for _, wo, weight in albedo_quadrature(np.radians(np.asarray(theta_i, float)), n_theta, n_phi):
        theta_o = np.degrees(np.arccos(np.clip(wo[:, 2], 0.0, 1.0)))  # below the horizon: weight 0
        phi_o = np.mod(np.degrees(np.arctan2(wo[:, 1], wo[:, 0])), 360.0)
        out.append((theta_o, phi_o, weight))
    return out


def _albedo_over_draws(model, draws: Mapping[str, np.ndarray], theta_i, n_theta: int = 256, n_phi: int = 128):
    """ρ(θi) (D, incidences) of the brightest channel, for D parameter sets at once (``_albedo_nodes``).

    One evaluation per incidence, each of every draw: D × n_theta × n_phi values at a time.
    """
    from .._evaluate import evaluate_draws

    out = []
    for t, (theta_o, phi_o, weight) in zip(np.asarray(theta_i, float), _albedo_nodes(theta_i, n_theta, n_phi)):
        f = evaluate_draws(model, draws, t, 0.0, theta_o, phi_o)
        out.append(_brightest_albedo(f.reshape(f.shape[0], f.shape[1], -1), weight))
    return np.stack(out, axis=1)


def _brightest_albedo(values: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """ρ = Σ weight · f_r over the quadrature nodes (``values`` (…, nodes, channels)), of the brightest channel."""
    return np.einsum("...nc,n->...c", values, weight).max(axis=-1)


def posterior_validity(posterior, *, draws: int = 100, theta_i=INCIDENCES, seed: int = 0) -> dict[str, Any]:
    """The probability, over ``draws`` posterior draws, that the largest directional albedo exceeds 1."""
    samples = posterior.samples
    rng = np.random.default_rng(seed)
    picks = rng.choice(len(samples), size=min(draws, len(samples)), replace=False)
    names = posterior.model.param_names
    chosen = {n: samples[picks, i] for i, n in enumerate(posterior.sample_names) if n in names}
    chosen.update({n: np.full(len(picks), float(v)) for n, v in posterior.fixed.items() if n in names})
    peaks = _albedo_over_draws(posterior.model, chosen, theta_i).max(axis=1)
    exceed = peaks > ALBEDO_LIMIT
    return {
        "draws": len(picks),
        "p_albedo_above_one": float(exceed.mean()),
        "max_albedo_median": float(np.median(peaks)),
        "max_albedo_q95": float(np.percentile(peaks, 95)),
        # the Monte-Carlo error of the probability, sqrt(p(1 − p)/n) (0 when every draw agrees)
        "p_stderr": float(np.sqrt(exceed.mean() * (1 - exceed.mean()) / len(picks))),
    }
