"""Problems: many independent fitting problems padded to one shape (materials, texels)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..data import Measurements
from ..fitting import LOSSES, loss_terms, sample_mask
from ..geometry import directions_from_degrees

if TYPE_CHECKING:
    from numpy.typing import ArrayLike


@dataclass(frozen=True, eq=False, kw_only=True)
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

    def take(self, index) -> Problems:
        """The problems at ``index`` (an index array or slice)."""
        return Problems(
            wi=self.wi[index],
            wo=self.wo[index],
            y=self.y[index],
            factor=self.factor[index],
            offset=self.offset[index],
            slope=self.slope[index],
            logarithmic=self.logarithmic,
            loss=self.loss,
            n_values=self.n_values[index],
        )

    def digest(self) -> str:
        """SHA-256 of every array (the data a checkpoint of these problems belongs to)."""
        import hashlib

        digest = hashlib.sha256()
        for name in ("wi", "wo", "y", "factor", "offset", "slope", "n_values"):
            array = np.ascontiguousarray(getattr(self, name))
            digest.update(f"{name}{array.shape}{array.dtype}".encode())
            digest.update(memoryview(array).cast("B"))  # pyright: ignore[reportArgumentType]  # an ndarray is a buffer
        return digest.hexdigest()

    def as_args(self):
        return (self.wi, self.wo, self.y, self.factor, self.offset, self.slope)


def problems_from_arrays(
    wi: ArrayLike,
    wo: ArrayLike,
    values: ArrayLike,
    *,
    stderr: ArrayLike | None = None,
    weight: ArrayLike | None = None,
    loss: str | None = None,
) -> Problems:
    """Problems from arrays: ``wi``, ``wo`` (B, N, 3) or (N, 3) shared; ``values`` (B, N) or (B, N, C).

    ``weight`` (B, N) ≥ 0 masks samples (0 = unused, e.g. padding or a texel
    a light does not reach); ``stderr`` like ``values`` enables the chi2
    loss, which is then the default (else ``log``).

    - ``wi``, ``wo``: unit vectors towards the light and the viewer (z along the normal); a sample
      with either at or below the horizon (z ≤ 0) is unused.
    - ``values``: f_r in 1/sr, C = 1 or 3 channels.
    - ``stderr``: one sigma, shaped like ``values``, finite and > 0 wherever the weight is > 0
      (default: none).
    - ``weight``: broadcast to (B, N) (default 1 everywhere).
    - ``loss``: a residual form of ``brdffit.LOSSES`` (default chi2 with ``stderr``, else log).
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
    terms = loss_terms(
        loss,
        values,
        stderr,
        weight=np.where(used, weight, 0.0)[..., None],
        cos_i=cos_i,
        sin_i=sin_i,
        sin_o=sin_o,
        used=used,
    )
    factor = np.where(used[..., None], terms.factor, 0.0)
    return Problems(
        wi=np.ascontiguousarray(wi),
        wo=np.ascontiguousarray(wo),
        y=values,
        factor=factor,
        offset=terms.offset,
        slope=terms.slope,
        logarithmic=terms.logarithmic,
        loss=loss,
        n_values=np.sum(factor != 0, axis=(1, 2)),
    )


def problems_from_measurements(
    measurements: Sequence[Measurements],
    *,
    loss: str | None = None,
    theta_max: float | None = None,
    retro_hole: float | None = None,
) -> Problems:
    """Pad several ``Measurements`` (any sample counts, same channels) into one batch.

    - ``measurements``: mono or RGB ``Measurements`` (not spectral: convert with
      ``Measurements.to_rgb()``), one problem each, in order; padded to the largest sample count.
    - ``loss``: a residual form of ``brdffit.LOSSES`` (default chi2 when every one has stderr, else
      log); when only some have stderr it must be given, and not chi2.
    - ``theta_max`` / ``retro_hole``: masks in degrees, as in ``brdffit.fit``: samples with θi or
      θo above ``theta_max``, or ωi within ``retro_hole`` of ωo, get weight 0; each sample's own
      ``weight`` is kept.
    """
    measurements = list(measurements)
    if not measurements:
        raise ValueError("no measurements to fit")
    spectral = next((m for m in measurements if m.spectral), None)
    if spectral is not None:
        raise ValueError(
            f"{spectral.source or 'measurements'}: batched fits take mono or RGB data, not {spectral.kind}; "
            "convert with Measurements.to_rgb() (the CLI's --to-rgb) or fit each spectrum with brdffit.fit"
        )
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
            stderr[b, :k] = m.stderr.reshape(k, -1)  # pyright: ignore[reportOptionalMemberAccess]  # checked: stderr given
    return problems_from_arrays(wi, wo, values, stderr=stderr, weight=weight, loss=loss)
