"""The channels of measurements and models: mono, RGB, or N wavelengths.

Mono data have one channel (``value``; model parameters ``kd``, ``ks``), RGB
three (``r, g, b``; ``kd_r`` … ``ks_b``) and spectral data one per wavelength
in nm (``450nm``; ``kd_450nm`` … — a fractional wavelength writes its point as
``p``: ``452p5nm``, so that every parameter name is an identifier).  In every
case one lobe shape is shared by all channels; only kd and ks are per channel.
"""

from __future__ import annotations

import math

import numpy as np

RGB_COLUMNS = ("r", "g", "b")
# the peak of the CIE photopic luminous efficiency V(λ): the channel a plot of spectral data shows
PHOTOPIC_PEAK_NM = 555.0


def wavelength_label(nm: float) -> str:
    """``450nm`` for 450, ``452p5nm`` for 452.5: the channel's name and parameter suffix."""
    return f"{float(nm):g}nm".replace(".", "p")


def checked_wavelengths(wavelengths, where: str = "wavelengths") -> tuple[float, ...]:
    """The wavelengths (nm) as floats: at least two, finite, > 0, increasing, with distinct labels."""
    values = tuple(float(w) for w in np.asarray(wavelengths, np.float64).ravel())
    if len(values) < 2:
        raise ValueError(f"{where}: spectral data need at least two wavelengths (one wavelength is mono data)")
    if not all(math.isfinite(w) and w > 0 for w in values):
        raise ValueError(f"{where}: every wavelength must be a finite number of nm > 0")
    if any(b <= a for a, b in zip(values, values[1:])):
        raise ValueError(f"{where}: wavelengths must increase")
    labels = [wavelength_label(w) for w in values]
    if len(set(labels)) != len(labels):
        raise ValueError(f"{where}: wavelengths closer than their printed precision ({', '.join(labels)})")
    return values


def channel_labels(channels: int, wavelengths: tuple[float, ...] = ()) -> tuple[str, ...]:
    """``("value",)``, ``("r", "g", "b")`` or one ``wavelength_label`` per wavelength."""
    if wavelengths:
        return tuple(wavelength_label(w) for w in wavelengths)
    return ("value",) if channels == 1 else RGB_COLUMNS


def display_channel(channels: int, wavelengths: tuple[float, ...] | None = ()) -> int | None:
    """The channel a one-channel plot shows: none for mono, green for RGB, the one nearest 555 nm for spectra."""
    if wavelengths:
        return int(np.argmin(np.abs(np.asarray(wavelengths) - PHOTOPIC_PEAK_NM)))
    return None if channels == 1 else 1
