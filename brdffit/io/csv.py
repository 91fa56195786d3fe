"""The brdffit measurement CSV format.


    # model: "beckmann"            <- '# key: value' lines are metadata (JSON or text)
    # any other '#' line is a comment
    theta_i,phi_i,theta_o,phi_o,value,stderr,weight
    30,0,30,180,1.234,0.012,1

Required: ``theta_i, phi_i, theta_o, phi_o`` (degrees, θ in [0, 90]) and
either ``value`` or ``r, g, b`` (BRDF in 1/sr).  Optional: ``stderr`` (or
``stderr_r, stderr_g, stderr_b``; one sigma, > 0) and ``weight`` (≥ 0).
Every error names ``file:line:column``.

Spectral data add a ``wavelength`` column (nm) to ``value``: one row per
geometry and wavelength, every geometry with every wavelength once, its
weight the same at each::

    theta_i,phi_i,theta_o,phi_o,wavelength,value,stderr
    30,0,30,180,450,1.234,0.012
    30,0,30,180,550,1.301,0.013

They are read as ``Measurements`` with one channel per wavelength, in the
order of the geometries' first rows; a file with one wavelength is mono.
"""

from __future__ import annotations

import json
import math
import re
import warnings
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from .._atomic import atomic_write
from ..data import ANGLE_COLUMNS, RGB_COLUMNS, Measurements

if TYPE_CHECKING:
    import os

_META = re.compile(r"^#\s*([A-Za-z_][\w.\-]*)\s*:\s?(.*)$")
_KNOWN = (
    set(ANGLE_COLUMNS)
    | {"value", "stderr", "weight", "wavelength"}
    | set(RGB_COLUMNS)
    | {f"stderr_{c}" for c in RGB_COLUMNS}
)


class MeasurementFileError(ValueError):
    """A measurement file that cannot be read; the message is ``file:line:column: what``."""

    def __init__(self, path, line, column, message):
        self.path, self.line, self.column = str(path), line, column
        where = f"{path}:{line}:{column}" if column else f"{path}:{line}"
        super().__init__(f"{where}: {message}")


def _parse_meta(text: str) -> Any:
    try:
        return json.loads(text)
    except ValueError:
        return text.strip()


def _check_header(path, line, columns):
    def fail(column, message):
        raise MeasurementFileError(path, line, column, message)

    seen = {}
    for index, name in enumerate(columns, 1):
        if name in seen:
            fail(index, f"duplicate column {name!r} (also column {seen[name]})")
        if name not in _KNOWN:
            fail(index, f"unknown column {name!r}; known columns: {', '.join(sorted(_KNOWN))}")
        seen[name] = index
    for name in ANGLE_COLUMNS:
        if name not in seen:
            fail(0, f"missing column {name!r} (required: {', '.join(ANGLE_COLUMNS)} and value or r,g,b)")
    rgb = [c for c in RGB_COLUMNS if c in seen]
    if "value" in seen and rgb:
        fail(seen[rgb[0]], "both 'value' and r,g,b columns: use one or the other")
    if "value" not in seen and len(rgb) != 3:
        missing = "'value'" if not rgb else ", ".join(repr(c) for c in RGB_COLUMNS if c not in seen)
        fail(0, f"missing column {missing} (values are 'value' or 'r', 'g', 'b')")
    stderr_rgb = [c for c in seen if c.startswith("stderr_")]
    if "value" in seen and stderr_rgb:
        fail(seen[stderr_rgb[0]], f"column {stderr_rgb[0]!r} needs r,g,b values; mono data uses 'stderr'")
    if rgb and "stderr" in seen:
        fail(seen["stderr"], "RGB data needs stderr_r, stderr_g, stderr_b, not 'stderr'")
    if stderr_rgb and len(stderr_rgb) != 3:
        fail(seen[stderr_rgb[0]], "give all three of stderr_r, stderr_g, stderr_b")
    if "wavelength" in seen and rgb:
        fail(seen["wavelength"], "a 'wavelength' column goes with 'value' (one row per wavelength), not r,g,b")
    return seen


class _Header(NamedTuple):
    """The header row of a measurement CSV and the metadata above it."""

    line: int  # 1-based line number of the header row
    cells: list[str]  # the header's cells, stripped
    columns: dict[str, int]  # known column name -> 1-based column number
    metadata: dict[str, Any]  # the ``# key: value`` lines before the header


class _Parsed(NamedTuple):
    """A measurement CSV read into one float64 table, before it becomes ``Measurements``."""

    header_line: int  # 1-based line number of the header row
    header: list[str]
    columns: dict[str, int]
    metadata: dict[str, Any]
    table: np.ndarray  # (rows, len(header)) float64, in file order
    line_numbers: np.ndarray  # (rows,) the 1-based line of each row, for error messages


def _header(path, lines: list[str]) -> _Header | None:
    """(line number, header cells, checked columns, metadata) of the first row that is not a comment or blank.

    ``#`` lines before it are metadata (``# key: value``) or comments; ``None`` when there is no such row.
    """
    metadata: dict[str, Any] = {}
    for number, raw in enumerate(lines, 1):
        line = raw.strip()
        if not line:
            continue
        if line.startswith("#"):
            match = _META.match(line)
            if match:
                metadata[match.group(1)] = _parse_meta(match.group(2))
            continue
        header = [cell.strip() for cell in line.split(",")]
        return _Header(line=number, cells=header, columns=_check_header(path, number, header), metadata=metadata)
    return None


def _read_lines(path, lines: list[str], start: int, header: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """The rows after the header (line ``start``), cell by cell, and each row's line number.

    Every error names ``file:line:column``.
    """
    rows: list[list[float]] = []
    numbers: list[int] = []
    for number, raw in enumerate(lines[start:], start + 1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        cells = [cell.strip() for cell in line.split(",")]
        if len(cells) != len(header):
            column = min(len(cells), len(header)) + 1
            raise MeasurementFileError(
                path, number, column, f"ragged row: {len(cells)} cells, the header has {len(header)}"
            )
        row = []
        for index, (name, cell) in enumerate(zip(header, cells), 1):
            try:
                value = float(cell)
            except ValueError:
                what = "empty cell" if not cell else f"cannot read {cell!r} as a number"
                raise MeasurementFileError(path, number, index, f"{what} in column {name!r}") from None
            if not math.isfinite(value):
                raise MeasurementFileError(path, number, index, f"{cell} is not finite in column {name!r}")
            if name in ("theta_i", "theta_o") and not 0.0 <= value <= 90.0:
                raise MeasurementFileError(
                    path, number, index, f"{name} = {cell} is outside [0, 90] degrees (θ is the zenith angle)"
                )
            if name.startswith("stderr") and value <= 0:
                raise MeasurementFileError(path, number, index, f"{name} = {cell} must be > 0")
            if name == "weight" and value < 0:
                raise MeasurementFileError(path, number, index, f"weight = {cell} must be ≥ 0")
            if name == "wavelength" and value <= 0:
                raise MeasurementFileError(path, number, index, f"wavelength = {cell} nm must be > 0")
            row.append(value)
        rows.append(row)
        numbers.append(number)
    if not rows:
        raise MeasurementFileError(path, len(lines), 0, "no data rows after the header")
    return np.array(rows, dtype=np.float64), np.array(numbers)


def _checked(table: np.ndarray, header: list[str], columns: dict[str, int]) -> np.ndarray | None:
    """``table`` if every cell keeps the rules of :func:`_read_lines`, else ``None``.

    Every cell a finite number, θ in [0, 90], stderr > 0, weight ≥ 0.
    """
    if table.ndim != 2 or table.shape[0] == 0 or table.shape[1] != len(header) or not np.all(np.isfinite(table)):
        return None
    for name, index in columns.items():
        column = table[:, index - 1]
        if name in ("theta_i", "theta_o") and np.any((column < 0.0) | (column > 90.0)):
            return None
        if name.startswith("stderr") and np.any(column <= 0):
            return None
        if name == "weight" and np.any(column < 0):
            return None
        if name == "wavelength" and np.any(column <= 0):
            return None
    return table


def _read_fast(path: Path) -> _Parsed | None:
    """The file as ``_Parsed`` (header line, header, columns, metadata, rows, line numbers), read with numpy's parser;
    ``None`` on anything odd.

    Only the lines up to the header are read as text; numpy then parses the
    rows from the file itself, so the file's text is never held whole.  A
    file this path does not take as it is — a comment or blank line among
    the rows, a cell that breaks a rule, text that is not UTF-8, a line
    break other than ``\\n``, ``\\r\\n`` or ``\\r`` — gives ``None``, and
    :func:`read_csv` reads it line by line, so every error message is the
    line-by-line reader's.
    """
    try:
        lines: list[str] = []
        with open(path, encoding="utf-8") as stream:
            for raw in stream:
                line = raw.rstrip("\n")
                if len(line.splitlines()) > 1:  # a break str.splitlines sees and the file's lines do not
                    return None
                lines.append(line)
                if line.strip() and not line.lstrip().startswith("#"):
                    break
        found = _header(path, lines)
        if found is None:
            return None
        start, header, columns, metadata = found
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # numpy warns of a file with no rows: the line reader says so
            table = np.loadtxt(
                path, delimiter=",", comments=None, skiprows=start, dtype=np.float64, ndmin=2, encoding="utf-8"
            )
    except (OSError, ValueError, UnicodeDecodeError):  # MeasurementFileError too: the full reader repeats it
        return None
    table = _checked(table, header, columns)
    # no comment or blank line among the rows (else numpy fails or _checked refuses): row k is on line start + 1 + k
    if table is None:
        return None
    return _Parsed(
        header_line=start,
        header=header,
        columns=columns,
        metadata=metadata,
        table=table,
        line_numbers=start + 1 + np.arange(len(table)),
    )


def _read_text(path: Path) -> _Parsed:
    """The file as ``_Parsed`` (header line, header, columns, metadata, rows, line numbers), from the text line by line;
    errors name places."""
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise MeasurementFileError(path, 0, 0, "no such file") from None
    except UnicodeDecodeError as error:
        raise MeasurementFileError(path, 1, 0, f"not a UTF-8 text file ({error.reason})") from None
    except OSError as error:
        raise MeasurementFileError(path, 0, 0, error.strerror or str(error)) from None
    lines = text.splitlines()
    found = _header(path, lines)
    if found is None:
        raise MeasurementFileError(path, max(len(lines), 1), 0, "empty file: no header row")
    table, line_numbers = _read_lines(path, lines, found.line, found.cells)
    return _Parsed(
        header_line=found.line,
        header=found.cells,
        columns=found.columns,
        metadata=found.metadata,
        table=table,
        line_numbers=line_numbers,
    )


def read_csv(path: str | os.PathLike[str]) -> Measurements:
    """Read and validate a measurement CSV file (see the module docstring).

    - ``path``: the file; it becomes the measurements' ``source``.
    """
    path = Path(path)
    parsed = _read_fast(path)
    if parsed is None:  # something in the file is wrong or unusual: the line-by-line reader reads it, or says where
        parsed = _read_text(path)
    columns, metadata, table, lines = parsed.columns, parsed.metadata, parsed.table, parsed.line_numbers
    table = np.ascontiguousarray(table.T)  # one contiguous row per column, kept by Measurements as it is
    column = lambda name: table[columns[name] - 1]  # noqa: E731
    if "wavelength" in columns:
        return _read_spectra(path, column, columns, metadata, lines)
    rgb = "value" not in columns
    values = np.stack([column(c) for c in RGB_COLUMNS], axis=1) if rgb else column("value")
    if rgb:
        stderr = np.stack([column(f"stderr_{c}") for c in RGB_COLUMNS], axis=1) if "stderr_r" in columns else None
    else:
        stderr = column("stderr") if "stderr" in columns else None
    return Measurements.from_owned_arrays(
        theta_i=column("theta_i"),
        phi_i=column("phi_i"),
        theta_o=column("theta_o"),
        phi_o=column("phi_o"),
        values=values,
        stderr=stderr,
        weight=column("weight") if "weight" in columns else None,
        metadata=metadata,
        source=str(path),
    )


def _read_spectra(path: Path, column, columns: dict[str, int], metadata: dict, lines: np.ndarray) -> Measurements:
    """Rows of (geometry, wavelength, value) as Measurements with one channel per wavelength."""
    wavelength = column("wavelength")
    wavelengths = np.unique(wavelength)
    stderr_rows = column("stderr") if "stderr" in columns else None
    weight_rows = column("weight") if "weight" in columns else None
    if len(wavelengths) == 1:  # one wavelength: mono data, the wavelength kept as metadata
        metadata = dict(metadata, wavelength_nm=float(wavelengths[0]))
        angles = [column(name) for name in ANGLE_COLUMNS]
        return Measurements(*angles, column("value"), stderr_rows, weight_rows, metadata, str(path))  # pyright: ignore[reportCallIssue]  # four angle columns
    angles = np.stack([column(name) for name in ANGLE_COLUMNS], axis=1)
    geometries, first, inverse, counts = np.unique(
        angles, axis=0, return_index=True, return_inverse=True, return_counts=True
    )
    inverse = inverse.ravel()
    channel = np.searchsorted(wavelengths, wavelength)
    code = inverse * len(wavelengths) + channel
    order = np.argsort(code, kind="stable")
    repeated = np.flatnonzero(code[order][1:] == code[order][:-1])
    if repeated.size:
        rows = order[repeated + 1]
        row = int(rows[np.argmin(lines[rows])])
        earlier = int(lines[order[repeated[np.argmin(lines[rows])]]])
        raise MeasurementFileError(
            path,
            int(lines[row]),
            columns["wavelength"],
            f"a second row at {wavelength[row]:g} nm for the geometry of line {earlier}",
        )
    short = np.flatnonzero(counts < len(wavelengths))
    if short.size:
        g = int(short[np.argmin(first[short])])
        present = set(channel[inverse == g].tolist())
        missing = [f"{wavelengths[k]:g}" for k in range(len(wavelengths)) if k not in present]
        raise MeasurementFileError(
            path,
            int(lines[first[g]]),
            0,
            f"this geometry has no row at {', '.join(missing[:5])}{' …' if len(missing) > 5 else ''} nm: "
            f"every geometry needs every wavelength of the file ({len(wavelengths)})",
        )
    # geometries in the order of their first rows
    rank = np.argsort(first, kind="stable")
    position = np.empty_like(rank)
    position[rank] = np.arange(len(rank))
    sample = position[inverse]
    values = np.empty((len(rank), len(wavelengths)))
    values[sample, channel] = column("value")
    stderr = None
    if stderr_rows is not None:
        stderr = np.empty_like(values)
        stderr[sample, channel] = stderr_rows
    weight = None
    if weight_rows is not None:
        weight = np.empty(len(rank))
        weight[sample[::-1]] = weight_rows[::-1]  # the first row of each geometry (the last assignment wins)
        differs = np.flatnonzero(weight[sample] != weight_rows)
        if differs.size:
            row = int(differs[np.argmin(lines[differs])])
            raise MeasurementFileError(
                path,
                int(lines[row]),
                columns["weight"],
                f"weight {weight_rows[row]:g} differs from the same geometry's weight at another wavelength: "
                "a weight belongs to a geometry",
            )
    try:
        theta_i, phi_i, theta_o, phi_o = np.ascontiguousarray(geometries[rank].T)
        return Measurements.from_owned_arrays(
            theta_i=theta_i,
            phi_i=phi_i,
            theta_o=theta_o,
            phi_o=phi_o,
            values=values,
            stderr=stderr,
            weight=weight,
            metadata=metadata,
            source=str(path),
            wavelengths=tuple(float(w) for w in wavelengths),
        )
    except ValueError as error:  # wavelengths that print alike
        raise MeasurementFileError(path, int(lines[0]), columns["wavelength"], str(error)) from None


def _format(value: float) -> str:
    # repr is the shortest string that round-trips: exact and deterministic
    text = repr(float(value))
    return text[:-2] if text.endswith(".0") else text


def _meta_text(value: Any) -> str:
    if isinstance(value, str) and "\n" not in value and _parse_meta(value) == value.strip():
        return value  # plain text that reads back as itself
    return json.dumps(value)


def write_csv(
    measurements: Measurements,
    path: str | os.PathLike[str],
    *,
    metadata: Mapping[str, Any] | None = None,
    comments: Iterable[str] = (),
    overwrite: bool = False,
) -> Path:
    """Write ``measurements`` as a CSV file, atomically; return its path.

    ``metadata`` (default: the measurements' own) becomes ``# key: value``
    lines; structured values are JSON.  Refuses an existing file unless
    ``overwrite`` is true, and never overwrites the measurements' source.

    - ``path``: the file to write; its directory must exist.
    - ``comments``: lines written first, each as ``# line``, before the metadata.
    """
    path = Path(path)
    metadata = dict(measurements.metadata if metadata is None else metadata)
    names = list(ANGLE_COLUMNS)
    data = [measurements.theta_i, measurements.phi_i, measurements.theta_o, measurements.phi_o]
    if measurements.spectral:  # one row per geometry and wavelength
        count = measurements.channels
        data = [np.repeat(a, count) for a in data]
        names += ["wavelength", "value"]
        data += [np.tile(measurements.wavelengths, len(measurements)), measurements.values.ravel()]  # pyright: ignore[reportArgumentType, reportCallIssue]  # spectral: wavelengths set
        if measurements.stderr is not None:
            names.append("stderr")
            data.append(measurements.stderr.ravel())
        if measurements.weight is not None:
            names.append("weight")
            data.append(np.repeat(measurements.weight, count))
    elif measurements.channels == 1:
        names.append("value")  # pyright: ignore[reportArgumentType]  # column names
        data.append(measurements.values)
        if measurements.stderr is not None:
            names.append("stderr")  # pyright: ignore[reportArgumentType]  # column names
            data.append(measurements.stderr)
    else:
        names += list(RGB_COLUMNS)
        data += list(measurements.values.T)
        if measurements.stderr is not None:
            names += [f"stderr_{c}" for c in RGB_COLUMNS]
            data += list(measurements.stderr.T)
    if measurements.weight is not None and not measurements.spectral:
        names.append("weight")  # pyright: ignore[reportArgumentType]  # column names
        data.append(measurements.weight)
    protect = [measurements.source] if measurements.source else []
    with atomic_write(path, overwrite=overwrite, protect=protect) as stream:
        for line in comments:
            stream.write(f"# {line}\n")
        for key, value in metadata.items():
            stream.write(f"# {key}: {_meta_text(value)}\n")
        stream.write(",".join(names) + "\n")
        for row in zip(*data):
            stream.write(",".join(_format(v) for v in row) + "\n")
    return path
