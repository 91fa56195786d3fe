"""Convergence diagnostics of an emcee chain: integrated autocorrelation time τ, ESS and split R̂."""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np

TAU_FACTOR = 50
RHAT_LIMIT = 1.01
QUANTILES = {"q2.5": 2.5, "q16": 16.0, "q50": 50.0, "q84": 84.0, "q97.5": 97.5}
TAU_MARGIN = 1.5  # τ estimated from a short chain runs low: suggest 50 τ × 1.5 after burn-in


def split_rhat(chain: np.ndarray, groups: int = 4) -> np.ndarray:
    """Split R̂ across walker groups, per parameter (Gelman et al. 2013, BDA3 §11.4).

    ``chain`` is (steps, walkers, parameters).  The walkers are dealt into
    ``groups`` groups; each group's samples in the first and in the second
    half of the chain form one "chain", so R̂ compares 2·groups pooled chains:
    it exceeds 1 when groups of walkers, or the two halves, disagree.
    """
    steps, walkers, dimension = chain.shape
    half = steps // 2
    groups = max(1, min(groups, walkers // 2))
    if half < 2:
        return np.full(dimension, np.inf)
    pieces = []
    size = walkers // groups  # equal groups (R̂ pools equal-length chains): a remainder of walkers sits out
    for members in np.arange(groups * size).reshape(groups, size):
        for part in (chain[:half, members], chain[half : 2 * half, members]):
            pieces.append(part.reshape(-1, dimension))
    stacked = np.stack(pieces)  # (2G, n, P)
    n = stacked.shape[1]
    within = stacked.var(axis=1, ddof=1).mean(axis=0)
    between = n * stacked.mean(axis=1).var(axis=0, ddof=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.sqrt(((n - 1) / n * within + between / n) / within)


def chain_diagnostics(sampler, chain, names, *, walkers, steps, burn, thin, default_burn=False) -> dict[str, Any]:
    """Acceptance, τ, ESS, split R̂ and the verdict; when not converged, the steps to ask for.

    The suggestion keeps TAU_MARGIN · 50 τ after burn-in, and with the default
    burn-in (a third of the chain, growing with ``steps``) counts that third too.
    """
    kept = chain[burn:]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        tau = np.atleast_1d(sampler.get_autocorr_time(discard=burn, tol=0, quiet=True))
    rhat = split_rhat(kept)
    length = steps - burn
    tau_max = float(np.nanmax(tau)) if np.isfinite(tau).any() else math.inf
    long_enough = math.isfinite(tau_max) and length >= TAU_FACTOR * tau_max
    mixed = bool(np.all(np.isfinite(rhat)) and np.max(rhat) <= RHAT_LIMIT)
    converged = long_enough and mixed
    if converged:
        message = (
            f"chain of {length} steps after burn-in = {length / tau_max:.0f} τ (≥ {TAU_FACTOR} τ), R̂ ≤ {RHAT_LIMIT}"
        )
    else:
        if math.isfinite(tau_max):
            after_burn = TAU_MARGIN * TAU_FACTOR * tau_max
            needed = int(math.ceil(after_burn * 1.5 if default_burn else after_burn + burn))
            needed = int(math.ceil(needed / 1000.0)) * 1000 if needed > 1000 else needed
        else:
            needed = 2 * steps
        reasons = []
        if not long_enough:
            reasons.append(
                f"the chain after burn-in is {length} steps = {length / tau_max:.1f} τ, short of {TAU_FACTOR} τ"
                if math.isfinite(tau_max)
                else "τ could not be estimated"
            )
        if not mixed:
            reasons.append(f"max R̂ = {np.nanmax(rhat):.3f} > {RHAT_LIMIT}")
        message = f"NOT CONVERGED: {'; '.join(reasons)}; run about {max(needed, 2 * steps)} steps (--steps)"
    return {
        "walkers": walkers,
        "steps": steps,
        "burn": burn,
        "thin": thin,
        "acceptance_fraction": float(np.mean(sampler.acceptance_fraction)),
        "autocorr_time": {n: float(t) for n, t in zip(names, tau)},
        "ess": {n: float(walkers * length / t) if t > 0 else None for n, t in zip(names, tau)},
        "rhat": {n: float(r) for n, r in zip(names, rhat)},
        "converged": converged,
        "message": message,
    }
