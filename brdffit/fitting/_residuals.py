"""Residual forms: how a model's prediction f is compared with the data y.

Every form is ``r = sqrt(weight) · g · (T(f) − T(y)) / scale`` per sample and
channel, shared by the fitter and the posterior:

==========  =======================================  ==============================
loss        r                                        use
==========  =======================================  ==============================
chi2        (f − y) / stderr                         data with stderr: χ² is absolute
absolute    f − y                                    plain least squares (1/sr)
relative    (f − y) / max(|y|, 1e-6·max|y|)          relative noise, no stderr
log         log(ε + f) − log(ε + y), ε = 1e-9·max|y|  log-normal noise, no stderr
ngan        (f − y) cos θi sqrt(sin θi sin θo)       Ngan et al. 2005 L2 metric
low_e1      (f − y) cos θi sqrt(sin θi)              Löw et al. 2012 E1
low_e2      [log(1 + f cos θi) − log(1 + y cos θi)] sqrt(sin θi)   Löw et al. 2012 E2
==========  =======================================  ==============================

The published metrics (Ngan L2 = Σ[(f − f_ref) cos θi]² sin θi sin θo, Löw
E1 and E2) are as implemented in bsdfbenchmark/bbm ``include/loss/``.  Log
forms use max(y, 0): negative noisy values carry no logarithm.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import jax.numpy as jnp
import numpy as np

from .._choices import LOSS_HELP, LOSSES  # noqa: F401 — JAX-free, so the CLI lists them without JAX
from ..data import Measurements
from ..geometry import separation_degrees


@dataclass(frozen=True, eq=False, kw_only=True)
class ResidualData:
    """Arrays for one residual form (numpy; become jax arrays inside jit).

    ``y``, ``scale``, ``factor`` have shape (n, C); ``wi``, ``wo`` (n, 3).
    ``offset`` and ``slope`` define T(v) = log(offset + slope · v) for log forms.
    """

    wi: np.ndarray
    wo: np.ndarray
    y: np.ndarray
    factor: np.ndarray  # sqrt(weight) · g / scale
    offset: np.ndarray
    slope: np.ndarray
    logarithmic: bool
    used: np.ndarray  # (n,) bool: weight > 0 and not masked

    @property
    def n_values(self) -> int:
        """Values that carry weight: masked samples, zero weights and the metrics' sin θ = 0 rows do not."""
        return int(np.sum((self.factor != 0) & self.used[:, None]))

    def as_args(self):
        return (self.wi, self.wo, self.y, self.factor, self.offset, self.slope)


SAMPLE_BUCKETS_PER_OCTAVE = 4


def sample_bucket(n: int) -> int:
    """The padded sample count of a fit of ``n`` samples: the next of 64 · 2^(k/4), rounded up to 16.

    Fits whose sample counts fall in one bucket (at most 19 % apart) share a compiled program.
    """
    size = 64
    k = 0
    while size < n:
        k += 1
        size = 16 * math.ceil(64 * 2 ** (k / SAMPLE_BUCKETS_PER_OCTAVE) / 16)
    return size


def padded_args(data: ResidualData) -> tuple[np.ndarray, ...]:
    """``data.as_args()`` with the sample axis padded to ``sample_bucket(n)``.

    The added rows copy the first sample with a factor of 0, as a masked sample has: their
    residuals and their rows of the Jacobian are exactly 0, so Σr², JᵀJ and the solution are
    those of the unpadded data, while files of similar size reuse one compiled solver.  Outputs
    per sample (the prediction, the Jacobian's rows) come back padded; the first n rows are the data's.
    """
    n = len(data.wi)
    extra = sample_bucket(n) - n
    if extra <= 0:
        return data.as_args()

    def pad(array, fill=None):
        array = np.asarray(array)
        if not array.ndim or array.shape[0] != n:  # a per-channel constant (log forms)
            return array
        rows = np.repeat(array[:1] if fill is None else np.full_like(array[:1], fill), extra, axis=0)
        return np.concatenate([array, rows])

    return (pad(data.wi), pad(data.wo), pad(data.y), pad(data.factor, 0.0), pad(data.offset), pad(data.slope))


def default_loss(measurements: Measurements) -> str:
    """chi2 when the data carry stderr, else log (unbiased for relative noise, unlike ``relative``)."""
    return "chi2" if measurements.stderr is not None else "log"


def sample_mask(
    measurements: Measurements, theta_max: float | None = None, retro_hole: float | None = None
) -> np.ndarray:
    """Samples to use: weight > 0, θi and θo ≤ theta_max, outside the retro hole."""
    m = measurements
    keep = np.ones(len(m), bool) if m.weight is None else m.weight > 0
    if theta_max is not None:
        keep &= (m.theta_i <= theta_max) & (m.theta_o <= theta_max)
    if retro_hole:
        keep &= separation_degrees(m.theta_i, m.phi_i, m.theta_o, m.phi_o) >= retro_hole
    return keep


def prepare(measurements: Measurements, loss: str, mask: np.ndarray | None = None) -> ResidualData:
    """The arrays of residual form ``loss`` for ``measurements`` (``mask``: samples to use)."""
    if loss not in LOSSES:
        raise ValueError(f"unknown loss {loss!r}; losses: {', '.join(LOSSES)}")
    m = measurements
    y = m.values.reshape(len(m), -1)
    used = np.ones(len(m), bool) if mask is None else np.asarray(mask, bool)
    weight = np.where(used, 1.0 if m.weight is None else m.weight, 0.0)[:, None]
    if loss == "chi2" and m.stderr is None:
        raise ValueError(
            f"{m.source or 'measurements'}: loss 'chi2' needs a stderr column; use loss 'relative', 'absolute' or 'log'"
        )
    stderr = None if m.stderr is None else m.stderr.reshape(len(m), -1)
    theta_i, theta_o = np.deg2rad(m.theta_i)[:, None], np.deg2rad(m.theta_o)[:, None]
    terms = loss_terms(
        loss, y, stderr, weight=weight, cos_i=np.cos(theta_i), sin_i=np.sin(theta_i), sin_o=np.sin(theta_o), used=used
    )
    wi, wo = m.directions()
    return ResidualData(wi=wi, wo=wo, y=y, **terms._asdict(), used=used)


class LossTerms(NamedTuple):
    """The arrays of a residual form: r = factor · (T(f) − T(y)), T(v) = log(offset + slope · v)
    when ``logarithmic``, else T(v) = v."""

    factor: np.ndarray
    offset: np.ndarray
    slope: np.ndarray
    logarithmic: bool


def loss_terms(loss: str, y, stderr, *, weight, cos_i, sin_i, sin_o, used) -> LossTerms:
    """The ``LossTerms`` of residual form ``loss``, over arrays of any batch shape.

    ``y`` and ``stderr`` are (..., n, C); ``weight``, ``cos_i``, ``sin_i``,
    ``sin_o`` broadcast against them ((..., n, 1)); ``used`` is (..., n) and
    sets the per-problem peak max|y| that scales the ``relative`` and
    ``log`` forms.  One problem or a padded batch of them: the same formulas.
    """
    y = np.asarray(y, float)
    ones = np.ones_like(y)
    peak = np.max(np.where(np.asarray(used)[..., None], np.abs(y), 0.0), axis=(-2, -1), keepdims=True)
    peak = np.where(peak > 0, peak, 1.0)  # all-zero data are rejected by the caller
    offset, slope, logarithmic = 0.0 * ones, ones, False
    if loss == "chi2":
        scale, geometry = stderr, ones
    elif loss == "absolute":
        scale, geometry = ones, ones
    elif loss == "relative":
        scale, geometry = np.maximum(np.abs(y), 1e-6 * peak), ones
    elif loss == "log":
        scale, geometry, logarithmic = ones, ones, True
        offset = 1e-9 * peak * ones
    elif loss == "ngan":
        scale, geometry = ones, cos_i * np.sqrt(sin_i * sin_o) * ones
    elif loss == "low_e1":
        scale, geometry = ones, cos_i * np.sqrt(sin_i) * ones
    elif loss == "low_e2":
        scale, geometry, logarithmic = ones, np.sqrt(sin_i) * ones, True
        offset, slope = ones, cos_i * ones
    else:
        raise ValueError(f"unknown loss {loss!r}; losses: {', '.join(LOSSES)}")
    factor = np.sqrt(weight) * geometry / scale
    return LossTerms(factor, offset, slope, logarithmic)


def residual_vector(prediction, y, factor, offset, slope, logarithmic: bool):
    """r for predictions ``prediction`` (n, C) against ``y``; flattened (jax-traceable)."""
    if logarithmic:
        difference = jnp.log(offset + slope * jnp.clip(prediction, 0.0, None)) - jnp.log(
            offset + slope * jnp.clip(y, 0.0, None)
        )
    else:
        difference = prediction - y
    return (factor * difference).reshape(-1)


def metrics(prediction: np.ndarray, measurements: Measurements, used: np.ndarray) -> dict[str, float]:
    """The literature's error metrics over the used samples (for comparison with published tables)."""
    m = measurements
    f = np.asarray(prediction).reshape(len(m), -1)[used]
    y = m.values.reshape(len(m), -1)[used]
    ti, to = np.deg2rad(m.theta_i[used])[:, None], np.deg2rad(m.theta_o[used])[:, None]
    cos_i = np.cos(ti)
    difference = (f - y) * cos_i
    return {
        "rmse": float(np.sqrt(np.mean((f - y) ** 2))),
        "ngan_l2": float(np.sum(difference**2 * np.sin(ti) * np.sin(to))),
        "low_e1": float(np.sum(difference**2 * np.sin(ti))),
        "low_e2": float(
            np.sum((np.log1p(np.clip(f, 0, None) * cos_i) - np.log1p(np.clip(y, 0, None) * cos_i)) ** 2 * np.sin(ti))
        ),
    }
