"""The MERL BRDF ``.binary`` format (Matusik et al. 2003): reader, writer and lookup.

Layout (little-endian, as written by MERL's tools):

    int32 dims[3] = (90, 90, 180)                      θh × θd × φd
    float64 red[90·90·180], green[…], blue[…]          index = φd + 180 (θd + 90 θh)

Values are multiplied by the colour scales 1/1500, 1.15/1500 and 1.66/1500
to give linear RGB BRDF values in 1/sr; a negative value marks a cell that was
not measured (it is treated as missing).  The index mapping follows MERL's
reference reader ``BRDFRead.cpp`` exactly:

* θh: non-linear, ``int(sqrt(θh / (π/2) · 90 · 90))``, 0 for θh ≤ 0, clamped to 89;
* θd: ``int(θd / (π/2) · 90)``, clamped to [0, 89];
* φd: reciprocity folds φd → φd + π for φd < 0; ``int(φd / π · 180)``, clamped to [0, 179].

Cell centres (used to tabulate and to turn a file into measurements) are
θh = ((i + ½)/90)² · 90°, θd = (j + ½) · 1°, φd = (k + ½) · 1°, with φh = 0;
each maps back to its own cell.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..geometry import half_difference

N_THETA_H, N_THETA_D, N_PHI_D = 90, 90, 180
DIMS = (N_THETA_H, N_THETA_D, N_PHI_D)
SCALE = np.array([1.0 / 1500.0, 1.15 / 1500.0, 1.66 / 1500.0])
CELLS = N_THETA_H * N_THETA_D * N_PHI_D
FILE_SIZE = 12 + 3 * CELLS * 8
# default sub-sampling when a file becomes Measurements: every θh cell, every 5th θd, every 10th φd
DEFAULT_STRIDE = (1, 5, 10)


@dataclass(frozen=True, eq=False)
class MerlTable:
    """A MERL table: ``rgb`` (90, 90, 180, 3) linear RGB in 1/sr (colour scales applied), NaN = missing."""

    rgb: np.ndarray
    source: str | None = None

    def lookup(self, wi, wo) -> np.ndarray:
        """f_r (..., 3) at unit-vector pairs, nearest cell as BRDFRead.cpp; 0 below the horizon, NaN if missing."""
        wi, wo = np.broadcast_arrays(np.asarray(wi, float), np.asarray(wo, float))
        theta_h, theta_d, phi_d = half_diff_angles(wi, wo)
        i, j, k = cell_index(theta_h, theta_d, phi_d)
        values = self.rgb[i, j, k]
        valid = (wi[..., 2] > 0) & (wo[..., 2] > 0)
        return np.where(valid[..., None], values, 0.0)

    @property
    def missing(self) -> int:
        return int(np.sum(np.isnan(self.rgb[..., 0])))


def half_diff_angles(wi: np.ndarray, wo: np.ndarray):
    """(θh, θd, φd) in radians, as std_coords_to_half_diff_coords of BRDFRead.cpp (d from ωi)."""
    x, _ = half_difference(wi, wo)
    theta_h = np.arctan2(x[..., 0], x[..., 2])
    theta_d = np.arccos(np.clip(x[..., 5], -1.0, 1.0))
    phi_d = np.arctan2(x[..., 4], x[..., 3])
    return theta_h, theta_d, phi_d


def cell_index(theta_h, theta_d, phi_d):
    """Cell indices (i, j, k) of angles in radians (BRDFRead.cpp's theta_half_index, theta_diff_index,
    phi_diff_index)."""
    theta_h, theta_d, phi_d = (np.asarray(a, float) for a in (theta_h, theta_d, phi_d))
    scaled = np.sqrt(np.clip(theta_h / (np.pi / 2) * N_THETA_H * N_THETA_H, 0.0, None))
    i = np.where(theta_h <= 0.0, 0, np.clip(scaled.astype(np.int64), 0, N_THETA_H - 1))
    j = np.clip((theta_d / (np.pi / 2) * N_THETA_D).astype(np.int64), 0, N_THETA_D - 1)
    phi = np.where(phi_d < 0.0, phi_d + np.pi, phi_d)
    k = np.clip((phi / np.pi * N_PHI_D).astype(np.int64), 0, N_PHI_D - 1)
    return i, j, k


def cell_centres():
    """(θh, θd, φd) in radians of every cell centre, each (90, 90, 180)."""
    theta_h = ((np.arange(N_THETA_H) + 0.5) / N_THETA_H) ** 2 * (np.pi / 2)
    theta_d = (np.arange(N_THETA_D) + 0.5) / N_THETA_D * (np.pi / 2)
    phi_d = (np.arange(N_PHI_D) + 0.5) / N_PHI_D * np.pi
    return np.meshgrid(theta_h, theta_d, phi_d, indexing="ij")


def directions_from_half_diff(theta_h, theta_d, phi_d):
    """(ωi, ωo) unit vectors from (θh, θd, φd) in radians with φh = 0 (ωo the mirror of ωi about h)."""
    theta_h, theta_d, phi_d = np.broadcast_arrays(*(np.asarray(a, float) for a in (theta_h, theta_d, phi_d)))
    d = np.stack([np.sin(theta_d) * np.cos(phi_d), np.sin(theta_d) * np.sin(phi_d), np.cos(theta_d)], axis=-1)
    ct, st = np.cos(theta_h), np.sin(theta_h)
    wi = np.stack([ct * d[..., 0] + st * d[..., 2], d[..., 1], -st * d[..., 0] + ct * d[..., 2]], axis=-1)
    h = np.stack([st, np.zeros_like(st), ct], axis=-1)
    wo = 2.0 * np.sum(wi * h, axis=-1, keepdims=True) * h - wi
    return wi, wo


def tabulate(brdf: Callable[[np.ndarray, np.ndarray], np.ndarray], source: str | None = None) -> MerlTable:
    """A ``MerlTable`` of ``brdf(wi, wo) -> (..., 3)`` at every cell centre; cells with a direction
    below the horizon are missing (as in MERL's own files)."""
    wi, wo = directions_from_half_diff(*cell_centres())
    rgb = np.empty(DIMS + (3,))
    for i in range(N_THETA_H):  # one θh slab at a time: bounded memory
        rgb[i] = brdf(wi[i], wo[i])
    below = (wi[..., 2] <= 0) | (wo[..., 2] <= 0)
    rgb[below] = np.nan
    return MerlTable(rgb, source)


def _error(path, message):
    from .csv import MeasurementFileError

    return MeasurementFileError(path, 0, 0, message)


def read_merl(path) -> MerlTable:
    """Read a MERL ``.binary`` file (see the module docstring); bad files raise a ValueError that names them."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as error:
        raise _error(path, f"cannot read: {error.strerror or error}") from None
    if len(raw) < 12:
        raise _error(path, f"not a MERL .binary file: {len(raw)} bytes, shorter than its 12-byte header")
    dims = tuple(int(v) for v in np.frombuffer(raw[:12], "<i4"))
    if dims != DIMS:
        raise _error(path, f"not a MERL .binary file: header dimensions {dims}, expected {DIMS} (θh, θd, φd)")
    if len(raw) != FILE_SIZE:
        what = "truncated" if len(raw) < FILE_SIZE else "too long"
        raise _error(
            path,
            f"{what}: {len(raw):,} bytes, a 90×90×180 MERL file has {FILE_SIZE:,} "
            "(12-byte header + 3 × 1,458,000 doubles)",
        )
    data = np.frombuffer(raw, "<f8", offset=12).reshape(3, *DIMS)
    if not np.all(np.isfinite(data)):
        raise _error(path, "contains NaN or infinite values")
    rgb = np.moveaxis(data, 0, -1) * SCALE
    rgb = np.where(rgb < 0, np.nan, rgb)
    return MerlTable(rgb, str(path))


def write_merl(table: MerlTable | np.ndarray, path, *, overwrite: bool = False) -> Path:
    """Write a table (MerlTable or (90, 90, 180, 3) array, 1/sr; NaN = missing → −1) atomically."""
    from ._atomic import atomic_write

    rgb = table.rgb if isinstance(table, MerlTable) else np.asarray(table, float)
    if rgb.shape != DIMS + (3,):
        raise ValueError(f"a MERL table is (90, 90, 180, 3), not {rgb.shape}")
    if np.any(rgb[np.isfinite(rgb)] < 0):
        raise ValueError("a MERL table cannot hold negative BRDF values (negative means missing)")
    raw = np.where(np.isnan(rgb), -1.0, rgb / SCALE)
    path = Path(path)
    with atomic_write(path, "wb", overwrite=overwrite) as stream:
        stream.write(np.asarray(DIMS, "<i4").tobytes())
        stream.write(np.ascontiguousarray(np.moveaxis(raw, -1, 0), "<f8").tobytes())
    return path


def to_measurements(table: MerlTable, stride=DEFAULT_STRIDE, theta_max: float | None = None):
    """``brdffit.Measurements`` (RGB) at the cell centres of every ``stride`` (θh, θd, φd) cell.

    Missing cells and directions below the horizon (or above ``theta_max``
    degrees) are left out.  ``stride=(1, 1, 1)`` gives every cell (≈ 1.1 M samples).
    """
    from ..data import Measurements

    si, sj, sk = (int(s) for s in stride)
    if min(si, sj, sk) < 1:
        raise ValueError(f"stride must be ≥ 1 in each axis, not {stride}")
    centres = [c[::si, ::sj, ::sk] for c in cell_centres()]
    rgb = table.rgb[::si, ::sj, ::sk].reshape(-1, 3)
    wi, wo = directions_from_half_diff(*centres)
    wi, wo = wi.reshape(-1, 3), wo.reshape(-1, 3)
    keep = (wi[:, 2] > 1e-9) & (wo[:, 2] > 1e-9) & np.all(np.isfinite(rgb), axis=1)
    angles = lambda w: (
        np.rad2deg(np.arccos(np.clip(w[:, 2], -1.0, 1.0))),  # noqa: E731
        np.mod(np.rad2deg(np.arctan2(w[:, 1], w[:, 0])), 360.0),
    )
    (theta_i, phi_i), (theta_o, phi_o) = angles(wi[keep]), angles(wo[keep])
    if theta_max is not None:
        inside = (theta_i <= theta_max) & (theta_o <= theta_max)
        theta_i, phi_i, theta_o, phi_o = (a[inside] for a in (theta_i, phi_i, theta_o, phi_o))
        values = rgb[keep][inside]
    else:
        values = rgb[keep]
    if not len(values):
        raise ValueError(f"{table.source or 'MERL table'}: no measured cells left")
    metadata = {
        "format": "merl",
        "converted_from": Path(table.source).name if table.source else None,
        "stride": [si, sj, sk],
        "missing_cells": table.missing,
        "units": "linear RGB BRDF in 1/sr (MERL colour scales applied); angles in degrees",
    }
    return Measurements(theta_i, phi_i, theta_o, phi_o, values, metadata=metadata, source=table.source)


def read_merl_measurements(path, stride=DEFAULT_STRIDE, theta_max: float | None = None):
    """Read a ``.binary`` file straight into ``brdffit.Measurements`` (see ``to_measurements``)."""
    return to_measurements(read_merl(path), stride=stride, theta_max=theta_max)
