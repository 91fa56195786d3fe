"""The measurement container that every later stage consumes."""

from __future__ import annotations

from collections.abc import Mapping
from contextvars import ContextVar
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from . import _html
from ._angles import directions_from_degrees, half_angle_degrees
from ._channels import RGB_COLUMNS, channel_labels, checked_wavelengths

ANGLE_COLUMNS = ("theta_i", "phi_i", "theta_o", "phi_o")
__all__ = ["ANGLE_COLUMNS", "RGB_COLUMNS", "Measurements"]


# set by Measurements.from_owned_arrays: the float64 arrays passed are a reader's own, kept rather than copied
_ADOPT: ContextVar[bool] = ContextVar("brdffit_measurements_adopt", default=False)


def _frozen(array) -> np.ndarray | None:
    if array is None:
        return None
    if _ADOPT.get() and type(array) is np.ndarray and array.dtype == np.float64:
        array = array.view()  # no copy; made read-only below (a view of a read-only array stays so)
    else:
        array = np.array(array, dtype=np.float64)
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class Measurements:
    """BRDF samples f_r(ωi, ωo) in 1/sr with their geometry and uncertainty.

    Angles are in degrees (θ from N, φ from X towards Y).  ``values`` has shape
    ``(n,)`` for mono data, ``(n, 3)`` for RGB, or ``(n, C)`` for spectral data
    at the C ``wavelengths`` (nm, increasing, C ≥ 2); ``stderr`` (one sigma) the
    same shape or ``None``; ``weight`` shape ``(n,)`` or ``None``.  Arrays are
    read-only copies.  ``metadata`` holds the file's ``# key: value`` lines.
    """

    theta_i: np.ndarray
    phi_i: np.ndarray
    theta_o: np.ndarray
    phi_o: np.ndarray
    values: np.ndarray
    stderr: np.ndarray | None = None
    weight: np.ndarray | None = None
    metadata: Mapping[str, Any] = field(default_factory=dict)
    source: str | None = None
    wavelengths: tuple[float, ...] | None = None

    def __post_init__(self):
        for name in ANGLE_COLUMNS + ("values", "stderr", "weight"):
            object.__setattr__(self, name, _frozen(getattr(self, name)))
        n = self.theta_i.shape[0] if self.theta_i.ndim else 0
        for name in ANGLE_COLUMNS:
            if getattr(self, name).shape != (n,):
                raise ValueError(f"{name} must have shape ({n},), not {getattr(self, name).shape}")
        if self.wavelengths is not None:
            wavelengths = checked_wavelengths(self.wavelengths, self.source or "measurements")
            object.__setattr__(self, "wavelengths", wavelengths)
            if self.values.shape != (n, len(wavelengths)):
                raise ValueError(
                    f"values must have shape ({n}, {len(wavelengths)}) for {len(wavelengths)} wavelengths, "
                    f"not {self.values.shape}"
                )
        elif self.values.shape not in ((n,), (n, 3)):
            raise ValueError(
                f"values must have shape ({n},) or ({n}, 3), not {self.values.shape} (spectral data need wavelengths)"
            )
        if self.stderr is not None and self.stderr.shape != self.values.shape:
            raise ValueError(f"stderr must have the shape of values {self.values.shape}")
        if self.stderr is not None and not np.all(np.isfinite(self.stderr) & (self.stderr > 0)):
            raise ValueError(f"{self.source or 'measurements'}: every stderr must be finite and > 0")
        if self.weight is not None and self.weight.shape != (n,):
            raise ValueError(f"weight must have shape ({n},)")
        object.__setattr__(self, "metadata", dict(self.metadata))

    @classmethod
    def from_owned_arrays(
        cls,
        *,
        theta_i: np.ndarray,
        phi_i: np.ndarray,
        theta_o: np.ndarray,
        phi_o: np.ndarray,
        values: np.ndarray,
        stderr: np.ndarray | None = None,
        weight: np.ndarray | None = None,
        metadata: Mapping[str, Any] | None = None,
        source: str | None = None,
        wavelengths: tuple[float, ...] | None = None,
    ) -> Measurements:
        """The constructor, for a reader whose float64 arrays nothing else holds: they are kept as
        read-only views rather than copied (a reader's peak memory is then its arrays once, not twice).

        Arrays of another dtype or type are copied as by the constructor; ``metadata=None`` is ``{}``.
        """
        token = _ADOPT.set(True)
        try:
            return cls(
                theta_i=theta_i,
                phi_i=phi_i,
                theta_o=theta_o,
                phi_o=phi_o,
                values=values,
                stderr=stderr,
                weight=weight,
                metadata={} if metadata is None else metadata,
                source=source,
                wavelengths=wavelengths,
            )
        finally:
            _ADOPT.reset(token)

    def __len__(self) -> int:
        return self.theta_i.shape[0]

    @property
    def channels(self) -> int:
        """1 for mono, 3 for RGB, the number of wavelengths for spectral data."""
        return 1 if self.values.ndim == 1 else self.values.shape[1]

    @property
    def spectral(self) -> bool:
        return self.wavelengths is not None

    @property
    def channel_names(self) -> tuple[str, ...]:
        """``("value",)``, ``("r", "g", "b")`` or one name per wavelength (``"450nm"``)."""
        return channel_labels(self.channels, self.wavelengths or ())

    @property
    def kind(self) -> str:
        """``"mono"``, ``"RGB"`` or ``"spectral (C wavelengths, a–b nm)"``."""
        if self.spectral:
            return f"spectral ({self.channels} wavelengths, {self.wavelengths[0]:g}–{self.wavelengths[-1]:g} nm)"  # pyright: ignore[reportOptionalSubscript]  # spectral: wavelengths set
        return "mono" if self.channels == 1 else "RGB"

    def to_rgb(self) -> Measurements:
        """Spectral measurements as linear sRGB (CIE 1931 2° observer, D65; ``brdffit.colour``).

        The conversion is a linear map M (C × 3) of each sample's spectrum, so
        independent per-wavelength errors σ become σ_rgb = sqrt(Σ_λ M²σ²).
        Mono and RGB measurements are returned as they are.
        """
        if not self.spectral:
            return self
        from .colour import linear_srgb_matrix

        matrix = linear_srgb_matrix(self.wavelengths)
        stderr = None if self.stderr is None else np.sqrt(self.stderr**2 @ matrix**2)
        metadata = dict(self.metadata, converted_from=f"{self.kind}, to linear sRGB (CIE 1931 2°, D65)")
        return Measurements.from_owned_arrays(
            theta_i=np.asarray(self.theta_i),
            phi_i=np.asarray(self.phi_i),
            theta_o=np.asarray(self.theta_o),
            phi_o=np.asarray(self.phi_o),
            values=self.values @ matrix,
            stderr=stderr,
            weight=self.weight,
            metadata=metadata,
            source=self.source,
        )

    def directions(self):
        """(ωi, ωo) as ``(n, 3)`` unit vectors in the local frame (read-only, computed once)."""
        return self._directions

    @cached_property
    def _directions(self) -> tuple[np.ndarray, np.ndarray]:
        # The arrays are immutable, so the geometry is computed once per object: a model
        # comparison or a refit from Python then pays for it once.
        wi, wo = (_frozen(v) for v in directions_from_degrees(self.theta_i, self.phi_i, self.theta_o, self.phi_o))
        return wi, wo  # pyright: ignore[reportReturnType]  # arrays in, arrays out

    @cached_property
    def half_angles(self) -> np.ndarray:
        """θh in radians of every sample: the angle between N and the half vector (computed once)."""
        return _frozen(np.deg2rad(half_angle_degrees(*self._directions)))  # pyright: ignore[reportReturnType]  # arrays in, arrays out

    def in_plane(self, tolerance: float = 1e-6) -> np.ndarray:
        """Mask of samples whose ωi, ωo and N share a plane (Δφ ≡ 0 or 180°, or θ = 0)."""
        # min(δ, |δ − 180°|, 360° − δ) < tolerance with δ = (φo − φi) mod 360°, in two arrays of n
        delta = np.subtract(self.phi_o, self.phi_i)
        np.mod(delta, 360.0, out=delta)
        gap = np.subtract(delta, 180.0)
        np.abs(gap, out=gap)
        np.minimum(delta, gap, out=gap)
        np.subtract(360.0, delta, out=delta)
        np.minimum(gap, delta, out=gap)
        del delta
        coplanar = gap < tolerance
        del gap
        coplanar |= self.theta_i < tolerance
        coplanar |= self.theta_o < tolerance
        return coplanar

    def _ranges(self) -> list[tuple[str, str]]:
        def span(a) -> str:
            return f"{np.min(a):.4g} … {np.max(a):.4g}" if a.size else "—"

        rows = [(name, span(getattr(self, name)) + " °") for name in ANGLE_COLUMNS]
        rows.append(("values", span(self.values) + " 1/sr"))
        rows.append(("stderr", "none" if self.stderr is None else span(self.stderr) + " 1/sr"))
        rows.append(("weight", "none" if self.weight is None else span(self.weight)))
        return rows

    def __repr__(self) -> str:
        where = f" from {self.source}" if self.source else ""
        planes = len(np.unique(self.theta_i)) if len(self) else 0
        return f"<Measurements: {len(self)} {self.kind} samples at {planes} incidence angle(s){where}>"

    def _repr_html_(self) -> str:
        """The notebook display: size, column ranges and the file's metadata."""
        rows = [("samples", f"{len(self)}"), ("channels", ", ".join(self.channel_names))]
        rows.append(("incidence angles", f"{len(np.unique(self.theta_i)) if len(self) else 0}"))
        rows += self._ranges()
        metadata = [(key, value) for key, value in self.metadata.items()]
        return _html.document(
            f"Measurements{f' from {self.source}' if self.source else ''}",
            _html.table(("column", "range"), rows),
            _html.table(("key", "value"), metadata, "Metadata") if metadata else "",
        )

    def signed_theta_o(self) -> np.ndarray:
        """θo signed positive on the specular side (φo = φi + 180°), for in-plane plots."""
        delta = np.mod(self.phi_o - self.phi_i, 360.0)
        back = np.minimum(delta, 360.0 - delta) < 90.0
        return np.where(back, -self.theta_o, self.theta_o)

    def select(self, mask) -> Measurements:
        """The samples where ``mask`` is true (metadata and source kept)."""
        mask = np.asarray(mask)
        pick = lambda a: None if a is None else a[mask]  # noqa: E731
        # the picked arrays are new (or views of these read-only ones): kept, not copied again
        return Measurements.from_owned_arrays(
            theta_i=self.theta_i[mask],
            phi_i=self.phi_i[mask],
            theta_o=self.theta_o[mask],
            phi_o=self.phi_o[mask],
            values=self.values[mask],
            stderr=pick(self.stderr),
            weight=pick(self.weight),
            metadata=self.metadata,
            source=self.source,
            wavelengths=self.wavelengths,
        )
