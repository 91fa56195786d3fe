"""UTIA anisotropic BRDF database files (``.bin``; Filip & Vávra 2014, 150 materials).

As the database's own loader (J. Filip, ``TBRDF.cpp``) and its ports read
them (ALTA ``plugins/data_io/utia.cpp``, ``dj_brdf.h`` ``djb::utia``): no
header, 3 × 6 × 48 × 6 × 48 little-endian float64 values (1,990,656 bytes),
in C order

    [channel R, G, B][θi][φi][θv][φv],   θ = 0°, 15°, …, 75°,  φ = 0°, 7.5°, …, 352.5°,

θ from the normal, φ absolute in the sample's frame, ``i`` towards the light.
Values are read as stored (ALTA's convention; ``dj_brdf`` rescales by 1/140,
which brdffit does not do).

* ``read_utia`` gives the 82,944 RGB samples of the grid as ``Measurements``.
* ``read_utia_table`` gives a ``UtiaTable``, which evaluates the material at
  any directions by the loaders' quadrilinear interpolation (φ wrapping, θ
  above 75° extrapolated linearly from the last two rows, 0 from 90°), so that
  ``brdffit synth --material FILE.bin`` measures it on any design.
* ``write_utia`` writes RGB measurements that hold the whole grid.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._atomic import atomic_write
from ..data import Measurements
from .csv import MeasurementFileError

SHAPE = (3, 6, 48, 6, 48)
THETA_STEP, PHI_STEP = 15.0, 7.5
SIZE = int(np.prod(SHAPE)) * 8


def grid_angles():
    """(θi, φi, θv, φv) in degrees of every cell, each of shape (6, 48, 6, 48)."""
    theta = np.arange(SHAPE[1]) * THETA_STEP
    phi = np.arange(SHAPE[2]) * PHI_STEP
    return np.meshgrid(theta, phi, theta, phi, indexing="ij")


@dataclass(frozen=True, eq=False)
class UtiaTable:
    """A UTIA BRDF table: ``rgb`` (6, 48, 6, 48, 3) in the file's units."""

    rgb: np.ndarray
    source: str | None = None

    def lookup(self, wi, wo) -> np.ndarray:
        """f_r (..., 3) at unit-vector pairs, quadrilinear in (θi, φi, θv, φv) as UTIA's loader; 0 below the surface."""
        wi, wo = np.broadcast_arrays(np.asarray(wi, float), np.asarray(wo, float))
        shape = wi.shape[:-1]
        wi, wo = wi.reshape(-1, 3), wo.reshape(-1, 3)
        corners = []
        for w in (wi, wo):
            theta = np.degrees(np.arccos(np.clip(w[:, 2], -1.0, 1.0))) / THETA_STEP
            phi = np.mod(np.degrees(np.arctan2(w[:, 1], w[:, 0])), 360.0) / PHI_STEP
            t0 = np.minimum(np.floor(theta), SHAPE[1] - 2).astype(int)  # above 75°: the last interval, extrapolated
            p0 = np.floor(phi).astype(int) % SHAPE[2]
            corners.append(((t0, t0 + 1), theta - t0, (p0, (p0 + 1) % SHAPE[2]), phi - np.floor(phi)))
        (ti, ft_i), (pi, fp_i) = (corners[0][0], corners[0][1]), (corners[0][2], corners[0][3])
        (tv, ft_v), (pv, fp_v) = (corners[1][0], corners[1][1]), (corners[1][2], corners[1][3])
        out = np.zeros((len(wi), 3))
        for a in (0, 1):
            wa = ft_i if a else 1.0 - ft_i
            for b in (0, 1):
                wb = fp_i if b else 1.0 - fp_i
                for c in (0, 1):
                    wc = ft_v if c else 1.0 - ft_v
                    for d in (0, 1):
                        wd = fp_v if d else 1.0 - fp_v
                        out += (wa * wb * wc * wd)[:, None] * self.rgb[ti[a], pi[b], tv[c], pv[d]]
        valid = (wi[:, 2] > 0) & (wo[:, 2] > 0)
        return np.where(valid[:, None], out, 0.0).reshape(*shape, 3)


def _table(path) -> np.ndarray:
    path = Path(path)
    try:
        size = path.stat().st_size
        if size != SIZE:
            raise MeasurementFileError(
                path, 0, 0, f"{size} bytes; a UTIA BRDF file holds {SIZE} (3 × 6 × 48 × 6 × 48 float64 values)"
            )
        data = np.fromfile(path, dtype="<f8")
    except OSError as error:
        raise MeasurementFileError(path, 0, 0, error.strerror or str(error)) from None
    bad = np.flatnonzero(~np.isfinite(data))
    if bad.size:
        raise MeasurementFileError(path, 0, 0, f"byte {bad[0] * 8}: value {data[bad[0]]} is not finite")
    return np.moveaxis(data.reshape(SHAPE), 0, -1)


def read_utia_table(path) -> UtiaTable:
    """The UTIA table in ``path`` (see the module docstring)."""
    return UtiaTable(_table(path), str(path))


def read_utia(path) -> Measurements:
    """The grid of a UTIA file as 82,944 RGB ``Measurements`` (see the module docstring)."""
    rgb = _table(path)
    theta_i, phi_i, theta_v, phi_v = (a.ravel() for a in grid_angles())
    metadata = {"format": "utia", "converted_from": Path(path).name}
    return Measurements(theta_i, phi_i, theta_v, phi_v, rgb.reshape(-1, 3), metadata=metadata, source=str(path))


def write_utia(measurements: Measurements, path, *, overwrite: bool = False) -> Path:
    """Write RGB measurements holding every cell of the UTIA grid as a ``.bin`` file, atomically."""
    path = Path(path)
    if measurements.channels != 3:
        raise ValueError(f"{path}: a UTIA file holds RGB values; these measurements are mono")
    cells = [
        np.round(np.asarray(a) / step, 6)
        for a, step in zip(
            (
                measurements.theta_i,
                np.mod(measurements.phi_i, 360.0),
                measurements.theta_o,
                np.mod(measurements.phi_o, 360.0),
            ),
            (THETA_STEP, PHI_STEP, THETA_STEP, PHI_STEP),
        )
    ]
    on_grid = np.all([(c == np.round(c)) & (c >= 0) & (c < n) for c, n in zip(cells, SHAPE[1:])], axis=0)
    if not on_grid.all():
        raise ValueError(
            f"{path}: {int((~on_grid).sum())} samples are not on the UTIA grid (θ = 0, 15, …, 75°; φ = 0, 7.5, …)"
        )
    table = np.full((*SHAPE[1:], 3), np.nan)
    table[tuple(c.astype(int) for c in cells)] = measurements.values
    if np.isnan(table).any():
        raise ValueError(
            f"{path}: {int(np.isnan(table[..., 0]).sum())} of the {int(np.prod(SHAPE[1:]))} UTIA cells have no sample"
        )
    protect = [measurements.source] if measurements.source else []
    with atomic_write(path, mode="wb", overwrite=overwrite, protect=protect) as stream:
        stream.write(np.ascontiguousarray(np.moveaxis(table, -1, 0), dtype="<f8").tobytes())
    return path
