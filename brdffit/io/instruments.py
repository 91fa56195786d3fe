"""Readers for gonioreflectometer files as instruments write them.

``lumos``: whitespace-separated columns ``zenith_i azimuth_i zenith_o azimuth_o brdf``
with ``#`` comments, as in the Scatterworks and MERL in-plane files of the
lumos-sat / satellite-optical-brightness projects (Fankhauser et al. 2023).
Their columns are *named* ``phi`` for the zenith and ``theta`` for the
azimuth (the opposite of brdffit), and in-plane zenith angles are signed: a
negative zenith means the direction lies at azimuth + 180°.  The mapping is

    θ = |zenith|,   φ = azimuth + (180° if zenith < 0 else 0°)  (mod 360°).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..data import Measurements
from ._text import number as parse_number
from .csv import MeasurementFileError

if TYPE_CHECKING:
    import os


def _unsign(zenith, azimuth):
    theta = np.abs(zenith)
    phi = np.mod(azimuth + np.where(zenith < 0, 180.0, 0.0), 360.0)
    return theta, phi


def read_lumos(path) -> Measurements:
    """Read a ``lumos``-convention file (see the module docstring)."""
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as error:
        raise MeasurementFileError(path, 0, 0, f"cannot read: {error}") from None
    rows, comments = [], []
    for number, raw in enumerate(lines, 1):
        line = raw.strip()
        if not line:
            continue
        if line.startswith("#"):
            comments.append(line.lstrip("#").strip())
            continue
        cells = line.split()
        if len(cells) != 5:
            raise MeasurementFileError(
                path,
                number,
                min(len(cells), 5) + 1,
                f"expected 5 columns (zenith_i azimuth_i zenith_o azimuth_o brdf), found {len(cells)}",
            )
        row = []
        for index, cell in enumerate(cells, 1):
            value = parse_number(path, number, index, cell)
            if index in (1, 3) and abs(value) > 90.0:
                raise MeasurementFileError(path, number, index, f"zenith {cell} is outside [-90, 90] degrees")
            row.append(value)
        rows.append(row)
    if not rows:
        raise MeasurementFileError(path, max(len(lines), 1), 0, "no data rows")
    table = np.array(rows)
    theta_i, phi_i = _unsign(table[:, 0], table[:, 1])
    theta_o, phi_o = _unsign(table[:, 2], table[:, 3])
    metadata = {
        "converted_from": path.name,
        "format": "lumos",
        "description": " / ".join(c for c in comments if c)[:500],
    }
    return Measurements(theta_i, phi_i, theta_o, phi_o, table[:, 4], metadata=metadata, source=str(path))


def read_merl_binary(path) -> Measurements:
    """A MERL ``.binary`` file (90 × 90 × 180 half/difference table) as RGB measurements at its cell
    centres, every θh cell, every 5th θd and 10th φd (see ``brdffit.io.merl``)."""
    from .merl import read_merl_measurements

    return read_merl_measurements(path)


def read_instrument(path: str | os.PathLike[str], format: str) -> Measurements:
    """Read ``path`` in ``format``, a name of ``brdffit.io.FORMATS`` (``brdffit.read_measurements`` also
    recognises the format itself)."""
    from .formats import format_named

    return format_named(format).read(path)
