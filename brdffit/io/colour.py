"""Spectra to linear sRGB, with colour-science's CIE tables (not hand-typed ones).

A reflectance spectrum S(λ) lit by CIE illuminant D65 I(λ) and seen by the
CIE 1931 2° standard observer (x̄, ȳ, z̄) has the tristimulus values

    X = Σ S(λ) I(λ) x̄(λ) Δλ / Σ I(λ) ȳ(λ) Δλ,   (Y, Z likewise),

so that a perfect white reflector has Y = 1; linear sRGB is then
M·(X, Y, Z) with IEC 61966-2-1's XYZ-to-sRGB matrix (white point D65, no
adaptation needed), and a white reflector is (1, 1, 1).  The sums run over
the observer's 1 nm table, 360–830 nm, with S interpolated linearly between
the measured wavelengths and held at its end values beyond them (as
Mitsuba's ``measured`` plugin does).  The tables and the matrix come from
colour-science (``colour.MSDS_CMFS``, ``colour.SDS_ILLUMINANTS``,
``colour.RGB_COLOURSPACES``), imported only when a spectrum is converted:
that import takes seconds.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np


@lru_cache(maxsize=8)
def _weights(wavelengths: tuple[float, ...]) -> np.ndarray:
    import colour

    cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"]
    grid = np.asarray(cmfs.wavelengths, np.float64)
    observer = np.asarray(cmfs.values, np.float64)  # (n, 3): x̄, ȳ, z̄
    illuminant = colour.SDS_ILLUMINANTS["D65"].copy().align(colour.SpectralShape(grid[0], grid[-1], 1))
    light = np.asarray(illuminant.values, np.float64)
    # S on the observer's grid is linear in the measured values: its matrix, column k for wavelength k
    measured = np.asarray(wavelengths, np.float64)
    identity = np.eye(len(measured))
    interpolate = np.stack([np.interp(grid, measured, identity[k]) for k in range(len(measured))], axis=1)
    xyz = interpolate.T @ (light[:, None] * observer) / np.sum(light * observer[:, 1])
    to_rgb = np.asarray(colour.RGB_COLOURSPACES["sRGB"].matrix_XYZ_to_RGB, np.float64)
    return xyz @ to_rgb.T  # (wavelengths, 3)


def spectra_to_linear_srgb(wavelengths, values) -> np.ndarray:
    """Linear sRGB (…, 3) of spectra ``values`` (…, len(wavelengths)) sampled at ``wavelengths`` (nm)."""
    wavelengths = tuple(float(w) for w in np.asarray(wavelengths, np.float64))
    if list(wavelengths) != sorted(wavelengths) or len(set(wavelengths)) != len(wavelengths):
        raise ValueError("wavelengths must increase")
    return np.asarray(values, np.float64) @ _weights(wavelengths)
