"""What the text readers share: reading a file's lines, numbers with their position, angles from vectors."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .csv import MeasurementFileError


def read_lines(path) -> list[str]:
    """The file's lines (``\\r`` removed), or ``MeasurementFileError`` if it cannot be read as text."""
    path = Path(path)
    try:
        text = path.read_bytes().decode("utf-8")
    except OSError as error:
        raise MeasurementFileError(path, 0, 0, error.strerror or str(error)) from None
    except UnicodeDecodeError as error:
        line = path.read_bytes()[: error.start].count(b"\n") + 1
        raise MeasurementFileError(path, line, 0, "not a text file (bytes that are not UTF-8)") from None
    lines = text.lstrip("\ufeff").replace("\r\n", "\n").replace("\r", "\n").split("\n")
    return lines[:-1] if lines and lines[-1] == "" else lines  # a final newline ends a line, not starts one


def number(path, line: int, column: int, cell: str) -> float:
    """``cell`` as a finite float, or an error naming ``path:line:column``."""
    try:
        value = float(cell)
    except ValueError:
        raise MeasurementFileError(path, line, column, f"cannot read {cell.strip()!r} as a number") from None
    if not math.isfinite(value):
        raise MeasurementFileError(path, line, column, f"{cell.strip()} is not finite")
    return value


def check_zenith(path, line: int, column: int, degrees: float) -> None:
    """A zenith angle must lie in [0°, 90°] (a little rounding past either end is allowed)."""
    if not -1e-9 <= degrees <= 90.0 + 1e-9:
        raise MeasurementFileError(path, line, column, f"zenith {degrees:.6g}° is outside [0, 90] degrees")


def degrees_from_vectors(vectors: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(θ, φ) in degrees of (n, 3) directions in the local frame (φ in [0°, 360°))."""
    vectors = np.asarray(vectors, float)
    length = np.linalg.norm(vectors, axis=-1)
    z = np.clip(vectors[..., 2] / np.where(length > 0, length, 1.0), -1.0, 1.0)
    theta = np.degrees(np.arccos(z))
    phi = np.mod(np.degrees(np.arctan2(vectors[..., 1], vectors[..., 0])), 360.0)
    return theta, phi


def fixed(value: float) -> str:
    """The shortest text that reads back as exactly ``value`` (Python's ``repr``)."""
    text = repr(float(value))
    return text[:-2] if text.endswith(".0") else text
