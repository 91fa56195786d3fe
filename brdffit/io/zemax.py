"""Zemax / Radiant Zemax tabular BSDF files (the "BSDF Data Interchange" text format, ``.bsdf``).

As the specification (Radiant Zemax, "BSDF Data Interchange File Format
Specification", R. Rykowski 2008; Zemax "Tabular BSDF data file format")
lays it out, and libbsdf (``Reader/ZemaxBsdfReader.cpp``) and Ansys'
``BSDF_converter.py`` read it:

    Source  Measured
    Symmetry  PlaneSymmetrical
    SpectralContent  Monochrome
    ScatterType  BRDF
    SampleRotation  1
    0
    AngleOfIncidence  2
    15 30
    ScatterAzimuth 3
    0 90 180
    ScatterRadial 4
    0 5 10 20

    Monochrome
    DataBegin
    TIS 0.13
    <one row per azimuth, one column per radial angle>   (a block per rotation, then per incidence)
    DataEnd

* Angles in degrees.  ``AngleOfIncidence`` is θi, ``SampleRotation`` the
  sample's rotation, read as φi (a rotated sample seen from a fixed source).
* ``ScatterRadial`` is the angle from the specular direction and
  ``ScatterAzimuth`` the angle about it, 0° pointing from the specular
  direction towards the surface normal, counter-clockwise (towards +y for
  φi = 0).  With ωr the mirror of ωi, X = (cos θi, 0, sin θi) and Y = (0, 1, 0)
  rotated by φi about the normal,

      ωo = sin r cos a · X + sin r sin a · Y + cos r · ωr.

* Cells whose direction is below the surface (written as 0) are not read,
  nor the copies of the specular value (radial 0) on every azimuth's row;
  ``PlaneSymmetrical`` files hold azimuths 0–180°, read as they are (the
  mirror half is not invented).  The ``TIS`` of each block goes into the
  metadata.  Only ``ScatterType BRDF`` is read.
* ``SpectralContent XYZ`` files hold three data sets, ``TristimulusX``,
  ``TristimulusY`` and ``TristimulusZ``, each ``DataBegin`` … ``DataEnd``
  with the blocks above; they are read as linear sRGB
  (``brdffit.colour.xyz_to_linear_srgb``), and RGB measurements are written
  as XYZ by the inverse matrix.

The writer needs measurements on a grid of this format (every incidence and
rotation × every azimuth × every radial angle above the surface), as a file
read here is; it writes 0 below the surface and computes each block's TIS
as 0 (unknown) unless the metadata holds the file's own.  It recovers each
sample's radial and azimuth angles from its direction, takes recovered angles
within a micro-degree of each other as one grid angle, and writes the one
specular sample of each block (radial 0) on every azimuth's row, so that a
file read here is written back on the grid it was read from.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .._atomic import atomic_write
from ..data import Measurements
from ._text import degrees_from_vectors, fixed, number, read_lines
from .csv import MeasurementFileError

LISTS = ("SampleRotation", "AngleOfIncidence", "ScatterAzimuth", "ScatterRadial")
TRISTIMULUS = ("TristimulusX", "TristimulusY", "TristimulusZ")  # the data sets of an XYZ file, in order
SYMMETRIES = {
    "planesymmetrical": "PlaneSymmetrical",
    "asymmetrical": "Asymmetrical",
    "asymmetrical4d": "ASymmetrical4D",
}
_DECIMALS = 6  # a recovered grid angle is written to a micro-degree
_SNAP = 1e-6  # degrees: recovered angles at most this far from a neighbour are one grid angle
_HORIZON = 1e-12  # a cell whose cos θo is at most this is below the surface: not read, written as 0


class _Tokens:
    """The file's whitespace-separated words with their line and column, ``#`` lines dropped."""

    def __init__(self, path, lines):
        self.path = path
        self.items = []
        for line_number, line in enumerate(lines, 1):
            if line.lstrip().startswith("#"):
                continue
            column = 0
            for word in line.split():
                column = line.index(word, column) + 1
                self.items.append((word, line_number, column))
                column += len(word) - 1
        self.position = 0
        self.last_line = max(len(lines), 1)

    def peek(self) -> str | None:
        return self.items[self.position][0] if self.position < len(self.items) else None

    def next(self, what: str):
        if self.position >= len(self.items):
            raise MeasurementFileError(self.path, self.last_line, 0, f"the file ends where {what} should be")
        item = self.items[self.position]
        self.position += 1
        return item

    def number(self, what: str) -> float:
        word, line, column = self.next(what)
        return number(self.path, line, column, word)

    def count(self, what: str) -> int:
        word, line, column = self.next(what)
        if not word.isdigit() or int(word) < 1:
            raise MeasurementFileError(self.path, line, column, f"{what} must be a count ≥ 1, not {word!r}")
        return int(word)

    def expect(self, keyword: str):
        word, line, column = self.next(keyword)
        if word.lower() != keyword.lower():
            raise MeasurementFileError(self.path, line, column, f"expected {keyword}, found {word!r}")
        return line


def specular_frame(theta_i, phi_i):
    """(X, Y, ωr) of the specular frame, each (n, 3), for incidence θi, φi in degrees."""
    t, p = np.radians(theta_i), np.radians(phi_i)
    cp, sp = np.cos(p), np.sin(p)
    x = np.stack([np.cos(t) * cp, np.cos(t) * sp, np.sin(t)], axis=-1)
    y = np.stack([-sp, cp, np.zeros_like(t)], axis=-1)
    r = np.stack([-np.sin(t) * cp, -np.sin(t) * sp, np.cos(t)], axis=-1)
    return x, y, r


def grid_directions(rotation, incidence, azimuth, radial) -> np.ndarray:
    """ωo (n, 3) of grid cells (degrees, any equal shapes, flattened):
    sin r cos a · X + sin r sin a · Y + cos r · ωr in the specular frame of each incidence."""
    x, y, mirror = specular_frame(np.ravel(incidence), np.ravel(rotation))
    r, a = np.radians(np.ravel(radial))[:, None], np.radians(np.ravel(azimuth))[:, None]
    return np.sin(r) * np.cos(a) * x + np.sin(r) * np.sin(a) * y + np.cos(r) * mirror


def read_zemax(path) -> Measurements:
    """Read a Zemax tabular BSDF file (see the module docstring)."""
    path = Path(path)
    tokens = _Tokens(path, read_lines(path))
    header: dict[str, str] = {}
    lists: dict[str, np.ndarray] = {}
    while tokens.peek() is not None and tokens.peek().lower() not in ("monochrome", "tristimulusx", "databegin"):  # pyright: ignore[reportOptionalMemberAccess]  # checked just before
        word, line, column = tokens.next("a keyword")
        key = next((k for k in LISTS if k.lower() == word.lower()), None)
        if key is not None:
            n = tokens.count(f"the number of {key} angles")
            lists[key] = np.array([tokens.number(f"{key} angle {k + 1} of {n}") for k in range(n)])
        elif word.lower() in ("source", "symmetry", "spectralcontent", "scattertype"):
            header[word.lower()] = tokens.next(f"the value of {word}")[0]
        else:
            raise MeasurementFileError(path, line, column, f"unknown keyword {word!r} in a Zemax BSDF header")
    for key in LISTS[1:]:
        if key not in lists:
            raise MeasurementFileError(path, tokens.last_line, 0, f"no {key} list: not a complete Zemax BSDF header")
    rotations = lists.get("SampleRotation", np.zeros(1))
    spectral = header.get("spectralcontent", "Monochrome")
    if spectral.lower() not in ("monochrome", "xyz"):
        raise MeasurementFileError(
            path, 1, 0, f"SpectralContent {spectral}: brdffit reads Monochrome and XYZ Zemax files"
        )
    sets = TRISTIMULUS if spectral.lower() == "xyz" else ("Monochrome",)
    scatter = header.get("scattertype", "BRDF")
    if scatter.upper() != "BRDF":
        raise MeasurementFileError(path, 1, 0, f"ScatterType {scatter}: brdffit reads reflection (BRDF) data")
    incidences, azimuths, radials = lists["AngleOfIncidence"], lists["ScatterAzimuth"], lists["ScatterRadial"]
    if np.any((incidences < 0) | (incidences >= 90)):
        raise MeasurementFileError(path, 1, 0, "AngleOfIncidence values must lie in [0, 90) degrees")
    table = np.empty((len(rotations), len(incidences), len(azimuths), len(radials), len(sets)))
    tis = np.empty((len(rotations), len(incidences), len(sets)))
    for c, name in enumerate(sets):
        if len(sets) > 1:
            tokens.expect(name)
        elif tokens.peek() is not None and tokens.peek().lower() == "monochrome":  # pyright: ignore[reportOptionalMemberAccess]  # checked just before
            tokens.next("Monochrome")
        tokens.expect("DataBegin")
        for r in range(len(rotations)):
            for i in range(len(incidences)):
                block = (
                    f"{name + ' ' if len(sets) > 1 else ''}block {r * len(incidences) + i + 1} "
                    f"(rotation {rotations[r]:g}°, incidence {incidences[i]:g}°)"
                )
                tokens.expect("TIS")
                tis[r, i, c] = tokens.number(f"the TIS of {block}")
                for a in range(len(azimuths)):
                    for k in range(len(radials)):
                        table[r, i, a, k, c] = tokens.number(f"value {k + 1} of row {a + 1} of {block}")
        tokens.expect("DataEnd")
    rot, inc, azi, rad = np.meshgrid(rotations, incidences, azimuths, radials, indexing="ij")
    wo = grid_directions(rot, inc, azi, rad)
    # the specular direction (radial 0) is one measurement, repeated on every azimuth's row: read it once
    first_azimuth = np.arange(len(azimuths))[None, None, :, None] == 0
    repeated = ((rad == 0) & ~first_azimuth).ravel()
    above = (wo[:, 2] > _HORIZON) & ~repeated
    theta_o, phi_o = degrees_from_vectors(wo[above])
    metadata = {
        "format": "zemax",
        "converted_from": path.name,
        "zemax_symmetry": header.get("symmetry", ""),
        "zemax_tis": {
            f"{rotations[r]:g},{incidences[i]:g}": float(tis[r, i, 0]) if len(sets) == 1 else tis[r, i].tolist()
            for r in range(len(rotations))
            for i in range(len(incidences))
        },
    }
    values = table.reshape(-1, len(sets))[above]
    if len(sets) > 1:
        from ..colour import xyz_to_linear_srgb

        values = xyz_to_linear_srgb(values)
        metadata["colour"] = "linear sRGB from the file's CIE XYZ data sets (IEC 61966-2-1)"
    return Measurements.from_owned_arrays(
        theta_i=inc.ravel()[above],
        phi_i=np.mod(rot.ravel()[above], 360.0),
        theta_o=theta_o,
        phi_o=phi_o,
        values=np.ascontiguousarray(values[:, 0] if len(sets) == 1 else values),
        metadata=metadata,
        source=str(path),
    )


def scatter_angles(measurements: Measurements):
    """(radial, azimuth) in degrees of every sample in the specular frame of its incidence."""
    x, y, mirror = specular_frame(measurements.theta_i, measurements.phi_i)
    _, wo = measurements.directions()
    # atan2(|ωo × ωr|, ωo · ωr), not arccos(ωo · ωr): arccos puts the mirror direction itself up to ~1e-6° off 0
    radial = np.degrees(np.arctan2(np.linalg.norm(np.cross(wo, mirror), axis=1), np.sum(wo * mirror, axis=1)))
    azimuth = np.mod(np.degrees(np.arctan2(np.sum(wo * y, axis=1), np.sum(wo * x, axis=1))), 360.0)
    azimuth[np.isclose(radial, 0.0, atol=1e-9)] = 0.0  # the specular direction itself has no azimuth
    return radial, azimuth


def _grid_axis(angles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(axis, index): the grid angles that recovered ``angles`` (degrees) sample, sorted, and each one's place.

    Sorted angles at most ``_SNAP`` apart are one grid angle (a chain of such steps too), written as its
    group's midpoint to ``_DECIMALS`` places.  Grouping by gaps, not by rounding each angle, keeps together
    two recoveries of one angle that fall either side of a rounding boundary (29.9999995° and 30.0000005°).
    Groups lie more than ``_SNAP`` apart, so no two midpoints round to one value.
    """
    order = np.argsort(angles, kind="stable")
    ordered = np.asarray(angles, float)[order]
    begins = np.diff(ordered, prepend=-np.inf) > _SNAP  # where a new grid angle begins
    starts = np.flatnonzero(begins)
    ends = np.append(starts[1:], len(ordered)) - 1
    index = np.empty(len(ordered), dtype=int)
    index[order] = np.cumsum(begins) - 1
    return np.round(0.5 * (ordered[starts] + ordered[ends]), _DECIMALS) + 0.0, index  # + 0.0: no -0.0


def write_zemax(measurements: Measurements, path, *, overwrite: bool = False) -> Path:
    """Write mono or RGB ``measurements`` on a Zemax grid as a tabular BSDF file, atomically (module docstring).

    RGB is written as ``SpectralContent XYZ`` (linear sRGB to CIE XYZ, IEC 61966-2-1).
    """
    path = Path(path)
    if measurements.spectral:
        raise ValueError(
            f"{path}: Zemax tabular BSDF files hold Monochrome or XYZ data, not {measurements.kind}; "
            "convert the spectra first (--to-rgb)"
        )
    sets = TRISTIMULUS if measurements.channels == 3 else ("Monochrome",)
    samples = measurements.values.reshape(len(measurements), -1)
    if len(sets) > 1:
        from ..colour import linear_srgb_to_xyz

        samples = linear_srgb_to_xyz(samples)
    radial, azimuth = scatter_angles(measurements)
    azimuth[azimuth > 360.0 - _SNAP] = 0.0  # the azimuth is circular: just short of 360° is 0°
    rotation = np.mod(measurements.phi_i, 360.0)
    rotation[rotation > 360.0 - _SNAP] = 0.0
    (axis_r, r), (axis_i, i), (axis_k, k) = (_grid_axis(a) for a in (rotation, measurements.theta_i, radial))
    # the specular direction (radial 0) has no azimuth: one sample, copied onto every azimuth's row below
    specular = axis_k[k] == 0.0
    axis_a, a = _grid_axis(azimuth[~specular]) if (~specular).any() else (np.zeros(1), np.zeros(0, int))
    axes = [axis_r, axis_i, axis_a, axis_k]
    cells = int(np.prod([len(axis) for axis in axes], dtype=float))
    shape = " × ".join(str(len(axis)) for axis in axes)
    if cells > 10 * len(measurements) + 1000:  # scattered samples: their grid would be mostly holes
        raise ValueError(
            f"{path}: the measurements are not on a Zemax grid (their angles span {shape} rotation × incidence × "
            f"azimuth × radial values for {len(measurements)} samples)"
        )
    table = np.full([*(len(axis) for axis in axes), len(sets)], np.nan)
    table[r[~specular], i[~specular], a, k[~specular]] = samples[~specular]
    for rr, ii, kk, value in zip(r[specular], i[specular], k[specular], samples[specular]):
        table[rr, ii, :, kk] = value  # the specular value on every azimuth's row, as the format repeats it
    below = np.repeat(grid_directions(*np.meshgrid(*axes, indexing="ij"))[:, 2] <= _HORIZON, len(sets))
    flat = table.ravel()
    missing = np.isnan(flat) & ~below
    if missing.any():
        raise ValueError(
            f"{path}: the measurements are not on a Zemax grid ({shape} rotation × incidence × azimuth × radial "
            f"angles, {int(missing.sum()) // len(sets)} cells above the surface without a sample)"
        )
    flat[below & np.isnan(flat)] = 0.0
    table = flat.reshape(table.shape)
    tis = measurements.metadata.get("zemax_tis", {}) if isinstance(measurements.metadata.get("zemax_tis"), dict) else {}
    symmetry = SYMMETRIES.get(str(measurements.metadata.get("zemax_symmetry", "")).lower())
    symmetry = symmetry or ("ASymmetrical4D" if len(axes[0]) > 1 else "Asymmetrical")
    protect = [measurements.source] if measurements.source else []
    with atomic_write(path, overwrite=overwrite, protect=protect) as stream:
        stream.write("Source\tMeasured\n")
        content = "XYZ" if len(sets) > 1 else "Monochrome"
        stream.write(f"Symmetry\t{symmetry}\nSpectralContent\t{content}\nScatterType\tBRDF\n")
        for name, axis in zip(LISTS, axes):
            stream.write(f"{name}\t{len(axis)}\n" + "\t".join(fixed(v) for v in axis) + "\n")
        for c, name in enumerate(sets):
            stream.write(f"\n{name}\nDataBegin\n")
            for r, rotation in enumerate(axes[0]):
                for i, incidence in enumerate(axes[1]):
                    known = tis.get(f"{rotation:g},{incidence:g}", 0.0)
                    known = known[c] if isinstance(known, list) and len(known) == len(sets) else known
                    stream.write(f"TIS {fixed(float(known) if isinstance(known, (int, float)) else 0.0)}\n")
                    for row in table[r, i, :, :, c]:
                        stream.write("\t".join(fixed(v) for v in row) + "\n")
            stream.write("DataEnd\n")
    return path
