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


def linear_srgb_matrix(wavelengths) -> np.ndarray:
    """M (len(wavelengths), 3): linear sRGB = spectrum @ M, for spectra sampled at ``wavelengths`` (nm)."""
    wavelengths = tuple(float(w) for w in np.asarray(wavelengths, np.float64))
    if list(wavelengths) != sorted(wavelengths) or len(set(wavelengths)) != len(wavelengths):
        raise ValueError("wavelengths must increase")
    matrix = _weights(wavelengths).view()
    matrix.setflags(write=False)  # the cached matrix is shared
    return matrix


def xyz_to_linear_srgb(values) -> np.ndarray:
    """Linear sRGB (…, 3) of CIE XYZ values (…, 3): IEC 61966-2-1's matrix (D65 white, so no adaptation)."""
    import colour

    to_rgb = np.asarray(colour.RGB_COLOURSPACES["sRGB"].matrix_XYZ_to_RGB, np.float64)
    return np.asarray(values, np.float64) @ to_rgb.T


def linear_srgb_to_xyz(values) -> np.ndarray:
    """CIE XYZ (…, 3) of linear sRGB values (…, 3): the exact inverse of ``xyz_to_linear_srgb``.

    The inverse of the standard's (rounded) XYZ-to-sRGB matrix, not colour-science's
    ``matrix_RGB_to_XYZ`` from the primaries (they differ by 1e-4), so that writing
    and reading back is the identity.
    """
    import colour

    to_rgb = np.asarray(colour.RGB_COLOURSPACES["sRGB"].matrix_XYZ_to_RGB, np.float64)
    return np.linalg.solve(to_rgb, np.asarray(values, np.float64).reshape(-1, 3).T).T.reshape(np.shape(values))


def spectra_to_linear_srgb(wavelengths, values) -> np.ndarray:
    """Linear sRGB (…, 3) of spectra ``values`` (…, len(wavelengths)) sampled at ``wavelengths`` (nm)."""
    return np.asarray(values, np.float64) @ linear_srgb_matrix(wavelengths)
