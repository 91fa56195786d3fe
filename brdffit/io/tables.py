"""Tabulated materials (MERL, UTIA and RGL files) as things a virtual gonioreflectometer measures.

``load_table(path)`` recognises the file (``brdffit/io/formats.py``) and
returns a ``TabulatedMaterial`` whose ``evaluate(θi, φi, θo, φo)`` (degrees)
is the file's own interpolation: MERL's nearest cell (``BRDFRead.cpp``),
UTIA's quadrilinear lookup, or Mitsuba's ``measured`` evaluation of an RGL
file (spectra as linear sRGB).  ``brdffit.datasets.measure`` and ``brdffit
synth --material FILE`` sample it on any design, as they do an NBRDF network.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._angles import directions_from_degrees


@dataclass(frozen=True)
class _LinearSrgb:
    """A spectral table seen in linear sRGB."""

    spectral: Any
    wavelengths = None

    def lookup(self, wi, wo) -> np.ndarray:
        from ..colour import spectra_to_linear_srgb

        return spectra_to_linear_srgb(self.spectral.wavelengths, self.spectral.lookup(wi, wo))


@dataclass(frozen=True, eq=False)
class TabulatedMaterial:
    """A measured material held as a table: ``table.lookup(ωi, ωo)`` gives f_r (…, channels)."""

    table: Any
    format: str
    source: str

    @property
    def wavelengths(self) -> tuple[float, ...] | None:
        """The wavelengths (nm) of a spectral table; ``None`` for an RGB one."""
        wavelengths = getattr(self.table, "wavelengths", None)
        return None if wavelengths is None else tuple(float(w) for w in wavelengths)

    def evaluate(self, theta_i, phi_i, theta_o, phi_o) -> np.ndarray:
        """f_r (n, channels) in 1/sr at angles in degrees (RGB, or one per wavelength); NaN where there is no value."""
        wi, wo = directions_from_degrees(*(np.asarray(a, float).ravel() for a in (theta_i, phi_i, theta_o, phi_o)))
        return np.asarray(self.table.lookup(wi, wo), np.float64)

    def as_rgb(self) -> TabulatedMaterial:
        """The material in linear sRGB (``brdffit.colour``): a spectral table converted at every lookup."""
        if self.wavelengths is None:
            return self
        return TabulatedMaterial(_LinearSrgb(self.table), self.format, self.source)

    def describe(self) -> dict[str, Any]:
        """What ``brdffit.datasets.measure`` records in the measurements' metadata."""
        return {"material": Path(self.source).name, "material_source": self.source, "material_format": self.format}


def load_table(path, format: str = "auto") -> TabulatedMaterial:
    """The tabulated material in ``path`` (a MERL ``.binary``, UTIA ``.bin`` or RGL ``.bsdf`` file)."""
    from .formats import detect, format_named

    found = detect(path).name if format in (None, "auto") else format_named(format).name
    if found == "merl":
        from .merl import read_merl

        table = read_merl(path)
    elif found == "utia":
        from .utia import read_utia_table

        table = read_utia_table(path)
    elif found == "rgl":
        from .rgl import read_rgl_table

        table = read_rgl_table(path)
    else:
        raise ValueError(f"{path}: a {found} file is a list of samples, not a table (a MERL, UTIA or RGL file)")
    return TabulatedMaterial(table, found, str(path))
