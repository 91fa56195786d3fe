"""ASTM E1392 BRDF exchange files (``.astm``), as the Cornell gonioreflectometer wrote them.

The format of ASTM E1392-96 "Standard Practice for Angle Resolved Optical
Scatter Measurements on Specular or Diffuse Surfaces", in the form that the
Cornell Program of Computer Graphics measurements use and that ALTA
(``plugins/data_io/astm.cpp``) and libbsdf (``Reader/AstmReader.cpp``) read:

    LAB_NAME Cornell University, Program of Computer Graphics
    SAMPLE_NAME Krylon Blue
    NUM_POINTS 1439
    VARS theta_i,phi_i,theta_s,phi_s,R,G,B

    0.872665,0.000000,0.573513,0.000000,-0.000794,0.005163,0.030536

* A header of ``KEYWORD value`` lines ends at ``VARS``, which names the
  comma-separated columns of every following row.  ``NUM_POINTS``, when
  present, must equal the number of rows.
* The first four columns are ``theta_i, phi_i, theta_s, phi_s`` in radians,
  both directions pointing away from the surface, azimuths absolute in
  (−π, π]: the specular direction is at φs = φi + π, as in brdffit.
* The remaining columns are the BRDF in 1/sr: ``R,G,B`` (read as RGB), one
  column (read as mono), one column per wavelength (``400nm,410nm,…``: read
  as spectral data) or ``X,Y,Z`` (CIE tristimulus BRDFs, read as linear sRGB
  with ``brdffit.colour.xyz_to_linear_srgb``).
* Values are kept as measured: the small negative values that noise gives
  (the Cornell files hold some) are not clamped, and a file that stores one
  half of the azimuth range is not mirrored.

The writer emits the header keywords held in the measurements' metadata
(``astm_*`` keys, from a file read here), ``NUM_POINTS`` and ``VARS``, then
rows in radians at full precision.  The format has no uncertainty or weight
columns: they are not written.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from .._atomic import atomic_write
from .._channels import checked_wavelengths
from ..data import RGB_COLUMNS, Measurements
from ._text import check_zenith, fixed, number, read_lines
from .csv import MeasurementFileError

ANGLES = ("theta_i", "phi_i", "theta_s", "phi_s")
MONO_COLUMN = "Integrated"  # what ALTA's ASTM reader takes as a single BRDF column (INV_STERADIAN)
_SPECTRAL = re.compile(r"^\d+(\.\d+)?\s*nm$", re.IGNORECASE)
# header keywords a written file carries from the metadata, in the Cornell files' order
KEYWORDS = (
    "LAB_NAME",
    "LAB_OPERATOR",
    "LAB_COMMENTS",
    "SYSTEM_NAME",
    "APERTURE",
    "SAMPLE_NAME",
    "SAMPLE_TYPE",
    "MEAS_NAME",
    "FILE_NAME",
    "MEAS_DATE",
    "MEAS_TIME",
)


def _header(path, lines):
    header: dict[str, str] = {}
    for number_, raw in enumerate(lines, 1):
        line = raw.strip()
        if not line:
            continue
        keyword, _, value = line.partition(" ")
        keyword = keyword.upper()
        if keyword == "VARS":
            names = [name.strip() for name in value.split(",")]
            return number_, header, names
        header[keyword] = value.strip()
    raise MeasurementFileError(path, max(len(lines), 1), 0, "no VARS line: not an ASTM E1392 file")


def _channels(path, line, names) -> list[str]:
    if [n.lower() for n in names[:4]] != list(ANGLES):
        raise MeasurementFileError(
            path, line, 6, f"VARS must begin with {','.join(ANGLES)}, not {','.join(names[:4]) or 'nothing'}"
        )
    channels = names[4:]
    if not channels:
        raise MeasurementFileError(path, line, 6, "VARS names no BRDF column after the four angles")
    if [c.upper() for c in channels] == ["R", "G", "B"] or len(channels) == 1:
        return channels
    if [c.upper() for c in channels] == ["X", "Y", "Z"]:
        return channels
    if all(_SPECTRAL.match(c) for c in channels):
        try:
            checked_wavelengths(_wavelengths(channels))
        except ValueError as error:
            raise MeasurementFileError(
                path, line, 6, f"spectral columns {channels[0]} … {channels[-1]}: {error}"
            ) from None
        return channels
    raise MeasurementFileError(
        path, line, 6, f"cannot read BRDF columns {','.join(channels)} (expected R,G,B, X,Y,Z, one, or 400nm,…)"
    )


def _wavelengths(channels) -> tuple[float, ...]:
    return tuple(float(c.lower().removesuffix("nm").strip()) for c in channels)


def read_astm(path) -> Measurements:
    """Read an ASTM E1392 file (see the module docstring)."""
    path = Path(path)
    lines = read_lines(path)
    vars_line, header, names = _header(path, lines)
    channels = _channels(path, vars_line, names)
    width = len(names)
    rows = []
    first_row = None
    for line_number in range(vars_line + 1, len(lines) + 1):
        line = lines[line_number - 1].strip()
        if not line:
            continue
        first_row = first_row or line_number
        cells = line.split(",")
        if len(cells) != width:
            raise MeasurementFileError(
                path, line_number, min(len(cells), width) + 1, f"expected {width} values, found {len(cells)}"
            )
        row = [number(path, line_number, column, cell) for column, cell in enumerate(cells, 1)]
        for column in (1, 3):
            check_zenith(path, line_number, column, np.degrees(row[column - 1]))
        rows.append(row)
    if not rows:
        raise MeasurementFileError(path, max(len(lines), 1), 0, "no data rows after VARS")
    if "NUM_POINTS" in header:
        declared = header["NUM_POINTS"]
        if not declared.isdigit() or int(declared) != len(rows):
            raise MeasurementFileError(
                path, first_row, 0, f"NUM_POINTS says {declared} rows; the file holds {len(rows)}"
            )
    table = np.array(rows)
    angles = np.degrees(table[:, :4])
    theta_i, theta_o = np.clip(angles[:, 0], 0.0, 90.0), np.clip(angles[:, 2], 0.0, 90.0)
    phi_i, phi_o = np.mod(angles[:, 1], 360.0), np.mod(angles[:, 3], 360.0)
    values = table[:, 4:] if len(channels) > 1 else table[:, 4]
    metadata = {"format": "astm", "converted_from": path.name}
    metadata.update({f"astm_{key.lower()}": value for key, value in header.items() if key != "NUM_POINTS"})
    metadata["astm_channels"] = ",".join(channels)
    wavelengths = None
    if [c.upper() for c in channels] == ["X", "Y", "Z"]:
        from ..colour import xyz_to_linear_srgb

        values = xyz_to_linear_srgb(values)
        metadata["colour"] = "linear sRGB from the file's CIE XYZ columns (IEC 61966-2-1)"
    elif len(channels) > 1 and _SPECTRAL.match(channels[0]):
        wavelengths = _wavelengths(channels)
    return Measurements.from_owned_arrays(
        theta_i=theta_i,
        phi_i=phi_i,
        theta_o=theta_o,
        phi_o=phi_o,
        values=np.ascontiguousarray(values),
        metadata=metadata,
        source=str(path),
        wavelengths=wavelengths,
    )


def write_astm(measurements: Measurements, path, *, overwrite: bool = False) -> Path:
    """Write ``measurements`` as an ASTM E1392 file, atomically (see the module docstring)."""
    path = Path(path)
    if measurements.spectral:
        channels = [f"{w:g}nm" for w in measurements.wavelengths]  # pyright: ignore[reportOptionalIterable]  # spectral: wavelengths set
    else:
        channels = [c.upper() for c in RGB_COLUMNS] if measurements.channels == 3 else [MONO_COLUMN]
    metadata = measurements.metadata
    values = measurements.values if measurements.channels > 1 else measurements.values[:, None]
    # azimuths in (−π, π], as the Cornell files hold them
    phi_i = np.radians(np.mod(measurements.phi_i + 180.0, 360.0) - 180.0)
    phi_o = np.radians(np.mod(measurements.phi_o + 180.0, 360.0) - 180.0)
    phi_i[phi_i == -np.pi], phi_o[phi_o == -np.pi] = np.pi, np.pi
    columns = [np.radians(measurements.theta_i), phi_i, np.radians(measurements.theta_o), phi_o, *values.T]
    protect = [measurements.source] if measurements.source else []
    with atomic_write(path, overwrite=overwrite, protect=protect) as stream:
        for keyword in KEYWORDS:
            value = metadata.get(f"astm_{keyword.lower()}")
            if keyword == "FILE_NAME":
                value = path.name
            elif keyword == "SAMPLE_NAME" and value is None:
                value = metadata.get("material") or metadata.get("description") or None
            if value not in (None, ""):
                stream.write(f"{keyword} {' '.join(str(value).split())}\n")
        stream.write(f"NUM_POINTS {len(measurements)}\n")
        stream.write(f"VARS {','.join([*ANGLES, *channels])}\n\n")
        for row in zip(*columns):
            stream.write(",".join(fixed(v) for v in row) + "\n")
    return path
