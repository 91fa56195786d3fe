"""RGL material database files (``.bsdf``; Dupuy & Jakob 2018, "An adaptive parameterization for
efficient material acquisition and rendering", ACM TOG 37(6)).

The container is Mitsuba's tensor file (``src/core/tensor.cpp``): the bytes
``tensor_file\\0``, version 1.0, a ``u32`` field count, then per field a
``u16`` name length, the name, ``u16`` ndim, ``u8`` dtype, ``u64`` offset and
ndim ``u64`` sizes; data in C order, little-endian.  The fields, and the
evaluation below, follow Mitsuba 3's ``measured`` plugin
(``src/bsdfs/measured.cpp``, ``Measured::eval``) and brdf-loader
(``powitacq.inl``):

* ``theta_i``, ``phi_i`` (radians): the incidences tabulated; ``phi_i`` of
  length ≤ 2 means isotropic (the tables then hold φm − φi).
* ``ndf`` D(ωm) and ``sigma`` σ(ωi) = ∫⟨ωi, ωm⟩₊ D dωm on the unit square,
  ``vndf`` (per incidence) the distribution of visible normals, and
  ``spectra`` (with ``wavelengths`` in nm) or ``rgb``: the reflectance R over
  the square the VNDF warps (the "sample" square).
* With u(θ) = √(2θ/π), u(φ) = (φ + π)/2π, ωm = (ωi + ωo)/‖ωi + ωo‖ and
  s = VNDF⁻¹(u(ωm) | φi, θi) (the inverse of the file's own piecewise-bilinear
  warp, Mitsuba's ``Marginal2D::invert``),

      f_r(ωi, ωo) cos θo = R(s; φi, θi, λ) · D(u(ωm)) / (4 σ(u(ωi)))

  (without the last factor when the file's ``jacobian`` flag is 0); every
  table is interpolated bilinearly, and linearly between tabulated
  incidences and wavelengths, as in Mitsuba.

``RglTable`` evaluates a file at any directions (``brdffit synth --material
FILE.bsdf``); ``read_rgl`` gives its samples as ``Measurements``: at every
tabulated incidence, the directions ωo of the sample square's grid nodes
(where the table is exact), with f_r as above, one channel per wavelength
for a spectral file (``Measurements.to_rgb`` makes them linear sRGB).  The
format is written from any material that can be evaluated at every direction
(a table or a model) by ``brdffit.io.rgl_writer``; scattered measurements give
no such material.
"""

from __future__ import annotations

import itertools
import struct
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, NoReturn

import numpy as np

from .._angles import unit_vectors
from ..data import Measurements
from ._text import degrees_from_vectors
from .csv import MeasurementFileError

MAGIC = b"tensor_file\x00"
DTYPES = {
    1: np.uint8,
    2: np.int8,
    3: np.uint16,
    4: np.int16,
    5: np.uint32,
    6: np.int32,
    7: np.uint64,
    8: np.int64,
    9: np.float16,
    10: np.float32,
    11: np.float64,
}
CODES = {np.dtype(v): k for k, v in DTYPES.items()}
REQUIRED = ("theta_i", "phi_i", "ndf", "sigma", "vndf", "jacobian")
_CHUNK = 512  # samples whose interpolated VNDF slices are held at once


def read_tensor_file(path) -> dict[str, np.ndarray]:
    """The fields of a tensor file, as read-only arrays (a clear error naming the byte otherwise)."""
    path = Path(path)
    try:
        buffer = path.read_bytes()
    except OSError as error:
        raise MeasurementFileError(path, 0, 0, error.strerror or str(error)) from None

    def fail(offset, message) -> NoReturn:
        raise MeasurementFileError(path, 0, 0, f"byte {offset}: {message}")

    if buffer[:12] != MAGIC:
        fail(0, "not a tensor file (it does not begin with 'tensor_file')")
    if len(buffer) < 18:
        fail(len(buffer), "the header is cut short")
    if tuple(buffer[12:14]) != (1, 0):
        fail(12, f"tensor file version {buffer[12]}.{buffer[13]}; brdffit reads version 1.0")
    (count,) = struct.unpack_from("<I", buffer, 14)
    position, fields = 18, {}
    for _ in range(count):
        start = position
        try:
            (length,) = struct.unpack_from("<H", buffer, position)
            name = buffer[position + 2 : position + 2 + length].decode("utf-8")
            position += 2 + length
            ndim, code, offset = struct.unpack_from("<HBQ", buffer, position)
            position += 11
            shape = struct.unpack_from(f"<{ndim}Q", buffer, position)
            position += 8 * ndim
        except (struct.error, UnicodeDecodeError):
            fail(start, "a field's header is cut short or unreadable")
        if code not in DTYPES:
            fail(start, f"field {name!r} has unknown data type code {code}")
        dtype = np.dtype(DTYPES[code]).newbyteorder("<")
        size = int(np.prod(shape, dtype=np.int64)) if ndim else 1
        if offset + size * dtype.itemsize > len(buffer):
            fail(offset, f"field {name!r} ({'×'.join(map(str, shape))} {dtype.name}) runs past the end of the file")
        fields[name] = np.frombuffer(buffer, dtype, size, offset).reshape(shape)
    return fields


def write_tensor_file(path, fields, *, overwrite: bool = False, protect=()) -> Path:
    """Write ``fields`` (name → array or text) as a tensor file, atomically; data aligned to 8 bytes.

    ``protect`` lists input files that must never be the target.
    """
    from .._atomic import atomic_write

    arrays = {
        name: np.frombuffer(value.encode("utf-8"), np.uint8) if isinstance(value, str) else np.ascontiguousarray(value)
        for name, value in fields.items()
    }
    header = bytearray(MAGIC + bytes([1, 0]) + struct.pack("<I", len(arrays)))
    size = len(header) + sum(2 + len(k.encode()) + 2 + 1 + 8 + 8 * v.ndim for k, v in arrays.items())
    offsets, position = {}, size
    for name, array in arrays.items():
        position = (position + 7) // 8 * 8
        offsets[name] = position
        position += array.nbytes
    for name, array in arrays.items():
        native = array.dtype.newbyteorder("=")
        if native not in CODES:
            raise ValueError(f"field {name!r}: a tensor file cannot hold {array.dtype}")
        encoded = name.encode("utf-8")
        code = CODES[native]
        header += struct.pack("<H", len(encoded)) + encoded
        header += struct.pack("<HBQ", array.ndim, code, offsets[name]) + struct.pack(f"<{array.ndim}Q", *array.shape)
    out = bytearray(position)
    out[: len(header)] = header
    for name, array in arrays.items():
        out[offsets[name] : offsets[name] + array.nbytes] = array.astype(array.dtype.newbyteorder("<")).tobytes()
    with atomic_write(path, mode="wb", overwrite=overwrite, protect=protect) as stream:
        stream.write(bytes(out))
    return Path(path)


def _interval(values: np.ndarray, p: np.ndarray):
    """Mitsuba's ``find_interval`` and weight: i in [0, n − 2] with values[i] < p, t clamped to [0, 1]."""
    i = np.clip(np.searchsorted(values, p, side="left") - 1, 0, len(values) - 2)
    t = np.clip((p - values[i]) / (values[i + 1] - values[i]), 0.0, 1.0)
    return i, t


class Marginal2D:
    """Mitsuba's ``Marginal2D<Float, Dim, Continuous=true>`` (``include/mitsuba/core/distr_2d.h``), vectorised.

    ``data`` has the parameters' axes first, then (H, W), W the fast (x) axis.
    """

    def __init__(self, data, params=(), *, normalize=True, sampling=True):
        data = np.asarray(data, np.float64)
        self.params = [np.asarray(p, np.float64) for p in params]
        self.h, self.w = data.shape[-2:]
        if self.h < 2 or self.w < 2:
            raise ValueError(f"a {self.h}×{self.w} table: every 2-D table needs at least 2×2 entries")
        self.data, self.cond, self.marg = data, None, None
        if sampling:
            cond = np.cumsum(0.5 / (self.w - 1) * (data[..., :, :-1] + data[..., :, 1:]), axis=-1)
            rows = cond[..., -1]
            marg = np.cumsum(0.5 / (self.h - 1) * (rows[..., :-1] + rows[..., 1:]), axis=-1)
            norm = 1.0 / marg[..., -1:] if normalize else np.ones_like(marg[..., -1:])
            self.cond, self.marg, self.data = cond * norm[..., None], marg * norm, data * norm[..., None]

    def blend(self, array, values, n: int) -> np.ndarray:
        """``array``'s slices interpolated linearly at each of ``n`` samples' parameter values: (n, …).

        A sum over the 2^D neighbouring slices, each gathered per sample, so memory stays (n, H, W).
        """
        values = [np.broadcast_to(np.asarray(p, np.float64), (n,)) for p in values]
        if not self.params:
            return np.broadcast_to(array, (n, *array.shape))
        if n > 1 and all(np.all(p == p[0]) for p in values):  # one incidence for every sample (a grid)
            return np.broadcast_to(
                self.blend(array, [p[:1] for p in values], 1)[0], (n, *array.shape[len(self.params) :])
            )
        corners = []
        for grid, p in zip(self.params, values):
            if len(grid) == 1:
                corners.append([(np.zeros(n, int), np.ones(n))])
            else:
                i, t = _interval(grid, p)
                corners.append([(i, 1.0 - t), (i + 1, t)])
        out = 0.0
        shape = (n, *([1] * (array.ndim - len(self.params))))
        for corner in itertools.product(*corners):
            weight = np.prod([w for _, w in corner], axis=0).reshape(shape)
            out = out + weight * array[tuple(index for index, _ in corner)]
        return out  # pyright: ignore[reportReturnType]  # a sum of slices: an array

    def eval(self, u, values=()):
        """Bilinear value at u (n, 2) of the interpolated table: (n,) or (n, channels)."""
        d = self.blend(self.data, values, len(u))
        x = np.clip(u[:, 0], 0.0, 1.0) * (self.w - 1)
        y = np.clip(u[:, 1], 0.0, 1.0) * (self.h - 1)
        ox, oy = np.minimum(x.astype(int), self.w - 2), np.minimum(y.astype(int), self.h - 2)
        fx, fy = x - ox, y - oy
        if d.ndim == 4:  # a channel axis between the samples and the square
            fx, fy = fx[:, None], fy[:, None]
        r = np.arange(len(u))
        v00, v10 = d[r, ..., oy, ox], d[r, ..., oy, ox + 1]
        v01, v11 = d[r, ..., oy + 1, ox], d[r, ..., oy + 1, ox + 1]
        return (1 - fy) * ((1 - fx) * v00 + fx * v10) + fy * ((1 - fx) * v01 + fx * v11)

    def invert(self, u, values):
        """The sample-square point that ``sample`` maps to u (n, 2)."""
        d, c, m = (self.blend(a, values, len(u)) for a in (self.data, self.cond, self.marg))
        w, h, r = self.w, self.h, np.arange(len(u))
        x, y = np.clip(u[:, 0], 0, 1) * (w - 1), np.clip(u[:, 1], 0, 1) * (h - 1)
        px, py = np.minimum(x.astype(int), w - 2), np.minimum(y.astype(int), h - 2)
        fx, fy = x - px, y - py
        c0 = d[r, py, px] + (d[r, py + 1, px] - d[r, py, px]) * fy
        c1 = d[r, py, px + 1] + (d[r, py + 1, px + 1] - d[r, py, px + 1]) * fy
        sx = fx * (c0 + (c1 - c0) * 0.5 * fx) / (w - 1)
        before = np.maximum(px - 1, 0)
        sx += np.where(px > 0, c[r, py, before] + (c[r, py + 1, before] - c[r, py, before]) * fy, 0.0)
        r0, r1 = c[r, py, w - 2], c[r, py + 1, w - 2]
        sx /= r0 + (r1 - r0) * fy
        sy = fy * (r0 + (r1 - r0) * 0.5 * fy) / (h - 1) + np.where(py > 0, m[r, np.maximum(py - 1, 0)], 0.0)
        return np.stack([sx, sy], axis=-1)

    @staticmethod
    def _segment(s, cells, v0, v1):
        s = s * 2.0 * cells
        curved = np.abs(v0 - v1) > 1e-4 * (v0 + v1)
        root = v0 - np.sqrt(np.maximum(v0 * v0 + s * (v1 - v0), 0.0))
        with np.errstate(divide="ignore", invalid="ignore"):
            out = np.where(curved, root / np.where(curved, v0 - v1, 1.0), s / np.where(v0 + v1 != 0, v0 + v1, 1.0))
        return out

    def sample(self, u, values):
        """The warp of sample-square points u (n, 2) to the table's square."""
        d, c, m = (self.blend(a, values, len(u)) for a in (self.data, self.cond, self.marg))
        w, h, r = self.w, self.h, np.arange(len(u))
        eps = np.finfo(np.float32).eps / 2
        x, y = np.clip(u[:, 0], eps, 1 - eps), np.clip(u[:, 1], eps, 1 - eps)
        row = np.minimum(np.sum(m[:, : h - 2] < y[:, None], axis=1), h - 2)
        y = y - np.where(row > 0, m[r, np.maximum(row - 1, 0)], 0.0)
        r0, r1 = c[r, row, w - 2], c[r, row + 1, w - 2]
        y = self._segment(y, h - 1, r0, r1)
        x = x * (r0 + (r1 - r0) * y)
        cumulative = c[r, row] + (c[r, row + 1] - c[r, row]) * y[:, None]
        col = np.minimum(np.sum(cumulative < x[:, None], axis=1), w - 2)
        x = x - np.where(col > 0, cumulative[r, np.maximum(col - 1, 0)], 0.0)
        c0 = d[r, row, col] + (d[r, row + 1, col] - d[r, row, col]) * y
        c1 = d[r, row, col + 1] + (d[r, row + 1, col + 1] - d[r, row, col + 1]) * y
        x = self._segment(x, w - 1, c0, c1)
        return np.stack([(col + x) / (w - 1), (row + y) / (h - 1)], axis=-1)


def theta_to_u(theta):
    return np.sqrt(np.maximum(theta, 0.0) * (2.0 / np.pi))


def phi_to_u(phi):
    return (phi + np.pi) / (2.0 * np.pi)


def u_to_theta(u):
    return u * u * (np.pi / 2.0)


def u_to_phi(u):
    return (2.0 * u - 1.0) * np.pi


def _elevation(w):
    """θ of unit vectors, robustly near the pole (Mitsuba's ``elevation``)."""
    return 2.0 * np.arcsin(np.clip(0.5 * np.sqrt(w[:, 0] ** 2 + w[:, 1] ** 2 + (w[:, 2] - 1.0) ** 2), 0.0, 1.0))


@dataclass(frozen=True, eq=False)
class RglTable:
    """An RGL ``.bsdf`` file, evaluated as Mitsuba's ``measured`` plugin does (module docstring)."""

    fields: dict
    source: str | None = None
    if TYPE_CHECKING:  # set by __post_init__ (not dataclass fields: a table is its fields and source)
        channels: np.ndarray = field(init=False)
        _warps: dict[str, Marginal2D] = field(init=False)

    def __post_init__(self):
        missing = [name for name in REQUIRED if name not in self.fields]
        if "spectra" not in self.fields and "rgb" not in self.fields:
            missing.append("spectra or rgb")
        if missing:
            raise MeasurementFileError(
                self.source or "RGL file", 0, 0, f"not an RGL BSDF file: no {', '.join(missing)}"
            )
        f = self.fields
        phi_i, theta_i = (np.asarray(f[k], np.float64) for k in ("phi_i", "theta_i"))
        table = f["spectra"] if "spectra" in f else f["rgb"]
        expected = (len(phi_i), len(theta_i))
        for name, array, ndim in (("vndf", f["vndf"], 4), ("spectra" if "spectra" in f else "rgb", table, 5)):
            if array.ndim != ndim or tuple(array.shape[:2]) != expected:
                raise MeasurementFileError(
                    self.source or "RGL file", 0, 0, f"field {name} has shape {array.shape}; expected {expected} first"
                )
        params = (phi_i, theta_i)
        channels = np.asarray(f["wavelengths"], np.float64) if "spectra" in f else np.arange(3.0)
        try:
            warps = {
                "ndf": Marginal2D(f["ndf"], normalize=False, sampling=False),
                "sigma": Marginal2D(f["sigma"], normalize=False, sampling=False),
                "vndf": Marginal2D(f["vndf"], params),
                "table": Marginal2D(table, params, normalize=False, sampling=False),
            }
        except ValueError as error:
            raise MeasurementFileError(self.source or "RGL file", 0, 0, str(error)) from None
        object.__setattr__(self, "_warps", warps)
        object.__setattr__(self, "channels", channels)

    @property
    def isotropic(self) -> bool:
        return len(self.fields["phi_i"]) <= 2

    @property
    def spectral(self) -> bool:
        return "spectra" in self.fields

    @property
    def wavelengths(self) -> np.ndarray | None:
        """The tabulated wavelengths in nm (``None`` for an RGB file)."""
        return np.asarray(self.fields["wavelengths"], np.float64) if self.spectral else None

    def _reduce(self, wi, wo):
        """Mitsuba's symmetry reduction of an anisotropic file whose φi covers half or a quarter turn."""
        phi = np.asarray(self.fields["phi_i"], np.float64)
        reduction = 0 if self.isotropic else int(np.rint(2 * np.pi / (phi[-1] - phi[0])))
        if reduction < 2:
            return wi, wo
        sy = wi[:, 1]
        sx = wi[:, 0] if reduction == 4 else sy
        flip_x = np.where((sx > 0) | ((sx == 0) & ~np.signbit(sx)), -1.0, 1.0)
        flip_y = np.where((sy > 0) | ((sy == 0) & ~np.signbit(sy)), -1.0, 1.0)
        scale = np.stack([flip_x, flip_y, np.ones_like(flip_x)], axis=-1)
        return wi * scale, wo * scale

    def brdf_cos(self, wi, wo) -> np.ndarray:
        """f_r cos θo (n, channels) at unit-vector pairs (n, 3); 0 below the surface."""
        wi, wo = (np.atleast_2d(np.asarray(a, np.float64)) for a in (wi, wo))
        out = np.zeros((len(wi), len(self.channels)))
        valid = np.flatnonzero((wi[:, 2] > 0) & (wo[:, 2] > 0))
        for start in range(0, len(valid), _CHUNK):
            rows = valid[start : start + _CHUNK]
            out[rows] = self._brdf_cos(*self._reduce(wi[rows], wo[rows]))
        return out

    def _brdf_cos(self, wi, wo):
        m = wi + wo
        m /= np.linalg.norm(m, axis=1, keepdims=True)
        theta_i, phi_i = _elevation(wi), np.arctan2(wi[:, 1], wi[:, 0])
        theta_m, phi_m = _elevation(m), np.arctan2(m[:, 1], m[:, 0])
        u_wi = np.stack([theta_to_u(theta_i), phi_to_u(phi_i)], axis=-1)
        u_m = np.stack([theta_to_u(theta_m), phi_to_u(phi_m - phi_i if self.isotropic else phi_m)], axis=-1)
        u_m[:, 1] -= np.floor(u_m[:, 1])
        warps = self._warps
        s = warps["vndf"].invert(u_m, (phi_i, theta_i))
        values = self._table(s, phi_i, theta_i)
        if int(self.fields["jacobian"][0]):
            values *= (warps["ndf"].eval(u_m) / (4.0 * warps["sigma"].eval(u_wi)))[:, None]
        return values

    def _table(self, s, phi_i, theta_i):
        """R at sample-square points s for every channel (n, channels), at the tabulated channels."""
        return self._warps["table"].eval(s, (phi_i, theta_i))

    def lookup(self, wi, wo) -> np.ndarray:
        """f_r (..., channels) in 1/sr at unit-vector pairs; 0 below the surface."""
        wi, wo = np.broadcast_arrays(np.asarray(wi, float), np.asarray(wo, float))
        shape = wi.shape[:-1]
        wi, wo = wi.reshape(-1, 3), wo.reshape(-1, 3)
        values = self.brdf_cos(wi, wo)
        cos_o = np.where(wo[:, 2] > 0, wo[:, 2], 1.0)
        return (values / cos_o[:, None]).reshape(*shape, len(self.channels))

    def grid_samples(self):
        """(ωi, ωo, f_r) at every tabulated incidence and every node of the sample square above the surface.

        At a node the table's value is exact: R there, times D/(4σ) (with ``jacobian``), over cos θo.
        """
        f, warps = self.fields, self._warps
        phi_i, theta_i = (np.asarray(f[k], np.float64) for k in ("phi_i", "theta_i"))
        table = warps["table"].data  # (φi, θi, channels, N, N)
        size = table.shape[-1]
        nodes = np.linspace(0.0, 1.0, size)
        sy, sx = np.meshgrid(nodes, nodes, indexing="ij")
        s = np.stack([sx.ravel(), sy.ravel()], axis=-1)
        jacobian = bool(int(f["jacobian"][0]))
        wis, wos, values = [], [], []
        for a, phi in enumerate(phi_i):
            for b, theta in enumerate(theta_i):
                u_m = warps["vndf"].sample(s, (np.full(len(s), phi), np.full(len(s), theta)))
                m = unit_vectors(u_to_theta(u_m[:, 0]), u_to_phi(u_m[:, 1]) + (phi if self.isotropic else 0.0))
                wi = np.broadcast_to(unit_vectors(np.array(theta), np.array(phi)), m.shape)
                wo = 2.0 * np.sum(m * wi, axis=1, keepdims=True) * m - wi
                keep = wo[:, 2] > 1e-6
                reflectance = table[a, b].reshape(table.shape[2], -1).T[keep]
                if jacobian:
                    u_wi = np.array([[theta_to_u(theta), phi_to_u(phi)]])
                    scale = warps["ndf"].eval(u_m[keep]) / (4.0 * warps["sigma"].eval(u_wi)[0])
                    reflectance = reflectance * scale[:, None]
                wis.append(wi[keep])
                wos.append(wo[keep])
                values.append(reflectance / wo[keep, 2:3])
        return np.concatenate(wis), np.concatenate(wos), np.concatenate(values)


def read_rgl_table(path) -> RglTable:
    """The RGL file in ``path`` as an evaluable table (see the module docstring)."""
    return RglTable(read_tensor_file(path), str(path))


def read_rgl(path) -> Measurements:
    """An RGL file's samples as ``Measurements``: RGB, or one channel per wavelength for a spectral file."""
    table = read_rgl_table(path)
    wi, wo, values = table.grid_samples()
    metadata = {"format": "rgl", "converted_from": Path(path).name}
    if "description" in table.fields:
        metadata["description"] = bytes(np.asarray(table.fields["description"], np.uint8)).decode("utf-8", "replace")[
            :500
        ]
    theta_i, phi_i = degrees_from_vectors(wi)
    theta_o, phi_o = degrees_from_vectors(wo)
    wavelengths = tuple(float(w) for w in table.wavelengths) if table.wavelengths is not None else None
    return Measurements(
        theta_i,
        phi_i,
        np.minimum(theta_o, 90.0),
        phi_o,
        values,
        metadata=metadata,
        source=str(path),
        wavelengths=wavelengths,
    )
