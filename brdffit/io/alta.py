"""ALTA data files: the text format of the ALTA BRDF-fitting library (Belcour et al.).

As ALTA's own reader and writer handle them (``sources/core/args.h``
``parse_header``, ``sources/core/data_storage.cpp``, the parameterisation
names of ``sources/core/params.cpp``):

    #DIM 4 3
    #PARAM_IN SPHERICAL_TL_PL_TV_PV
    #PARAM_OUT RGB_COLOR
    #VS 1
    0.5235987755982988	0	0.5235987755982988	3.141592653589793	0.12	0.1	0.08	0.01	0.01	0.01

* ``#KEY value`` header lines; ``# `` (hash and space) is a comment; the
  header ends at ``#ALTA END HEADER`` or at the first line that does not
  start with ``#``.  ``#DIM nX nY`` is required.
* Rows: nX coordinates, nY outputs, then with ``#VS 1`` one half-width per
  output, with ``#VS 2`` two offsets (below, above) per output; any
  whitespace separates them.  brdffit reads a ``#VS 1`` half-width as the
  one-sigma standard error, and a ``#VS 2`` pair as its mean.
* Coordinates (``#PARAM_IN``), all angles in radians, both directions
  pointing away from the surface, L the light (ωi) and V the view (ωo):
  ``SPHERICAL_TL_PL_TV_PV`` [θL, φL, θV, φV]; ``ISOTROPIC_TV_TL_DPHI``
  [θV, θL, φL − φV] (V at φ = 0); ``CARTESIAN`` [Vx, Vy, Vz, Lx, Ly, Lz];
  ``RUSIN_TH_TD_PD`` [θh, θd, φd] (Rusinkiewicz, as MERL; φh = 0).
* Outputs (``#PARAM_OUT``): ``INV_STERADIAN`` (mono BRDF, 1/sr) or
  ``RGB_COLOR`` (RGB BRDF); without the line, one output is read as the
  first and three as the second.  Other parameterisations and outputs are refused
  with their name.

The writer uses ``SPHERICAL_TL_PL_TV_PV``, tab-separated values at full
precision and ``#VS 1`` when the measurements have standard errors.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .._angles import unit_vectors
from .._atomic import atomic_write
from ..data import Measurements
from ._text import degrees_from_vectors, fixed, number, read_lines
from .csv import MeasurementFileError

# coordinates each parameterisation has
PARAM_IN = {"SPHERICAL_TL_PL_TV_PV": 4, "ISOTROPIC_TV_TL_DPHI": 3, "CARTESIAN": 6, "RUSIN_TH_TD_PD": 3}
PARAM_OUT = {"INV_STERADIAN": 1, "RGB_COLOR": 3}


def _header(path, lines):
    header: dict[str, tuple[int, str]] = {}
    comments = []
    for number_, raw in enumerate(lines, 1):
        line = raw.strip()
        if not line.startswith("#"):
            return number_, header, comments
        if line.startswith("# ") or line == "#":
            comments.append(line[1:].strip())
            continue
        key, _, value = line[1:].partition(" ")
        if key.upper() == "ALTA" and value.split()[:1] == ["END"]:
            return number_ + 1, header, comments
        header[key.upper()] = (number_, value.strip())
    return len(lines) + 1, header, comments


def _dimensions(path, header):
    if "DIM" not in header:
        raise MeasurementFileError(path, 1, 0, "no #DIM line: not an ALTA data file")
    line, value = header["DIM"]
    parts = value.split()
    if len(parts) != 2 or not all(p.isdigit() for p in parts):
        raise MeasurementFileError(path, line, 6, f"#DIM must give two integers (nX nY), not {value!r}")
    n_in, n_out = int(parts[0]), int(parts[1])
    line, param_in = header.get("PARAM_IN", (1, "UNKNOWN_INPUT"))
    if param_in not in PARAM_IN:
        raise MeasurementFileError(
            path, line, 0, f"#PARAM_IN {param_in}: brdffit reads {', '.join(PARAM_IN)} (angles in radians)"
        )
    if PARAM_IN[param_in] != n_in:
        raise MeasurementFileError(
            path, header["DIM"][0], 6, f"{param_in} has {PARAM_IN[param_in]} coordinates, #DIM says {n_in}"
        )
    # without #PARAM_OUT, one output is a BRDF and three are RGB
    line, param_out = header.get("PARAM_OUT", (1, {1: "INV_STERADIAN", 3: "RGB_COLOR"}.get(n_out, "UNKNOWN_OUTPUT")))
    if param_out not in PARAM_OUT:
        raise MeasurementFileError(path, line, 0, f"#PARAM_OUT {param_out}: brdffit reads {', '.join(PARAM_OUT)}")
    if PARAM_OUT[param_out] != n_out:
        raise MeasurementFileError(
            path, header["DIM"][0], 6, f"{param_out} has {PARAM_OUT[param_out]} outputs, #DIM says {n_out}"
        )
    line, vs = header.get("VS", (1, "0"))
    if vs not in ("0", "1", "2"):
        raise MeasurementFileError(path, line, 5, f"#VS must be 0, 1 or 2, not {vs!r}")
    return param_in, param_out, n_in, n_out, int(vs)


def _directions(param_in: str, coordinates: np.ndarray):
    """(ωi, ωo) unit vectors from the coordinates of ``param_in``."""
    if param_in == "CARTESIAN":
        return coordinates[:, 3:6], coordinates[:, 0:3]
    if param_in == "RUSIN_TH_TD_PD":
        from .merl import directions_from_half_diff

        return directions_from_half_diff(coordinates[:, 0], coordinates[:, 1], coordinates[:, 2])
    if param_in == "SPHERICAL_TL_PL_TV_PV":
        theta_l, phi_l, theta_v, phi_v = coordinates.T
    else:  # ISOTROPIC_TV_TL_DPHI: V at φ = 0, L at φ = Δφ
        theta_v, theta_l, phi_l = coordinates.T
        phi_v = np.zeros_like(theta_v)

    return unit_vectors(theta_l, phi_l), unit_vectors(theta_v, phi_v)


def read_alta(path) -> Measurements:
    """Read an ALTA text data file (see the module docstring)."""
    path = Path(path)
    lines = read_lines(path)
    start, header, comments = _header(path, lines)
    if header.get("FORMAT", (0, ""))[1].lower() == "binary":
        raise MeasurementFileError(
            path, header["FORMAT"][0], 0, "ALTA's binary data files are not read; convert to text"
        )
    param_in, param_out, n_in, n_out, vs = _dimensions(path, header)
    width = n_in + n_out * (1 + vs)
    rows = []
    for line_number in range(start, len(lines) + 1):
        line = lines[line_number - 1].strip()
        if not line or line.startswith("#"):
            continue
        cells = line.split()
        if len(cells) != width:
            what = f"{n_in} coordinates, {n_out} output(s)" + (f" and {n_out * vs} interval value(s)" if vs else "")
            raise MeasurementFileError(
                path, line_number, min(len(cells), width) + 1, f"expected {width} values ({what}), found {len(cells)}"
            )
        rows.append([number(path, line_number, column, cell) for column, cell in enumerate(cells, 1)])
    if not rows:
        raise MeasurementFileError(path, max(len(lines), 1), 0, "no data rows")
    table = np.array(rows)
    wi, wo = _directions(param_in, table[:, :n_in])
    theta_i, phi_i = degrees_from_vectors(wi)
    theta_o, phi_o = degrees_from_vectors(wo)
    for name, theta in (("light (ωi)", theta_i), ("view (ωo)", theta_o)):
        bad = np.flatnonzero(theta > 90.0 + 1e-9)
        if bad.size:
            raise MeasurementFileError(
                path, _row_line(lines, start, bad[0]), 1, f"the {name} direction is below the surface"
            )
    values = table[:, n_in : n_in + n_out]
    stderr = None
    if vs:
        intervals = table[:, n_in + n_out :].reshape(len(table), n_out, vs)
        stderr = intervals.mean(axis=2)
        bad = np.flatnonzero(~np.all(stderr > 0, axis=1))
        if bad.size:
            raise MeasurementFileError(
                path, _row_line(lines, start, bad[0]), n_in + n_out + 1, "an interval must be > 0"
            )
    if n_out == 1:
        values = values[:, 0]
        stderr = None if stderr is None else stderr[:, 0]
    metadata = {"format": "alta", "converted_from": path.name, "alta_param_in": param_in, "alta_param_out": param_out}
    metadata.update(
        {
            f"alta_{key.lower()}": value
            for key, (_, value) in header.items()
            if key not in ("DIM", "PARAM_IN", "PARAM_OUT", "VS")
        }
    )
    if comments:
        metadata["description"] = " / ".join(c for c in comments if c)[:500]
    return Measurements(
        np.clip(theta_i, 0.0, 90.0),
        phi_i,
        np.clip(theta_o, 0.0, 90.0),
        phi_o,
        values,
        stderr,
        metadata=metadata,
        source=str(path),
    )


def _row_line(lines, start, row) -> int:
    """The line number of data row ``row`` (0-based)."""
    seen = -1
    for line_number in range(start, len(lines) + 1):
        line = lines[line_number - 1].strip()
        if line and not line.startswith("#"):
            seen += 1
            if seen == row:
                return line_number
    return start


def write_alta(measurements: Measurements, path, *, overwrite: bool = False) -> Path:
    """Write ``measurements`` as an ALTA text data file, atomically (see the module docstring)."""
    path = Path(path)
    n_out = measurements.channels
    values = measurements.values.reshape(len(measurements), n_out)
    columns = [
        np.radians(a) for a in (measurements.theta_i, measurements.phi_i, measurements.theta_o, measurements.phi_o)
    ]
    columns += list(values.T)
    if measurements.stderr is not None:
        columns += list(measurements.stderr.reshape(len(measurements), n_out).T)
    protect = [measurements.source] if measurements.source else []
    with atomic_write(path, overwrite=overwrite, protect=protect) as stream:
        description = measurements.metadata.get("description") or measurements.metadata.get("material")
        if description:
            stream.write(f"# {' '.join(str(description).split())}\n")
        stream.write(f"#DIM 4 {n_out}\n#PARAM_IN SPHERICAL_TL_PL_TV_PV\n")
        stream.write(f"#PARAM_OUT {'INV_STERADIAN' if n_out == 1 else 'RGB_COLOR'}\n")
        stream.write(f"#VS {0 if measurements.stderr is None else 1}\n")
        for row in zip(*columns):
            stream.write("\t".join(fixed(v) for v in row) + "\n")
    return path
