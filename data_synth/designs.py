"""Acquisition designs: where a gonioreflectometer puts its source and detector.

Every design returns a ``Design``: angle arrays in degrees (θ from N,
φ from X towards Y) plus a description that is written into the CSV header.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from brdffit._angles import unit_vectors
from brdffit.geometry import separation_degrees


@dataclass(frozen=True, eq=False)
class Design:
    """Sample directions in degrees (θ from N, φ from X towards Y) and the description written to the CSV."""

    theta_i: np.ndarray
    phi_i: np.ndarray
    theta_o: np.ndarray
    phi_o: np.ndarray
    description: dict[str, Any] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.theta_i)

    def limited(self, theta_max: float | None = None, retro_hole: float | None = None) -> Design:
        """Drop samples with θi or θo above ``theta_max`` and those where source and
        detector would collide: the angle between ωi and ωo below ``retro_hole`` degrees."""
        keep = np.ones(len(self), bool)
        if theta_max is not None:
            keep &= (self.theta_i <= theta_max) & (self.theta_o <= theta_max)
        if retro_hole:
            keep &= separation_degrees(self.theta_i, self.phi_i, self.theta_o, self.phi_o) >= retro_hole
        description = dict(self.description, theta_max=theta_max, retro_hole=retro_hole)
        return Design(self.theta_i[keep], self.phi_i[keep], self.theta_o[keep], self.phi_o[keep], description)


def _make(theta_i, phi_i, theta_o, phi_o, /, **description) -> Design:
    arrays = [np.asarray(a, float).ravel() for a in np.broadcast_arrays(theta_i, phi_i, theta_o, phi_o)]
    return Design(*arrays, description=description)


def in_plane(theta_i: Sequence[float] = (0, 15, 30, 45, 60, 75), step: float = 1.0, theta_max: float = 85.0) -> Design:
    """In-plane scans: the light at (θi, φi = 0), the detector swept through the
    plane of incidence from θo = −θmax to +θmax in ``step`` degrees.

    Positive θo lies on the specular side (φo = 180°), negative on the light's
    side (φo = 0°), like the instrument files in ``tests/data``.
    """
    signed = np.arange(-theta_max, theta_max + 1e-9, step)
    ti, so = np.meshgrid(np.asarray(theta_i, float), signed, indexing="ij")
    return _make(
        ti,
        0.0,
        np.abs(so),
        np.where(so > 0, 180.0, 0.0),
        kind="in_plane",
        theta_i=list(map(float, theta_i)),
        step=step,
        theta_max=theta_max,
    )


def hemisphere(
    theta_i: Sequence[float] = (0, 20, 40, 60, 75),
    theta_step: float = 5.0,
    phi_step: float = 10.0,
    theta_max: float = 85.0,
) -> Design:
    """Full-hemisphere grid: each θi (φi = 0) × θo in [0, θmax] × φo in [0, 360)."""
    theta_o = np.arange(0.0, theta_max + 1e-9, theta_step)
    phi_o = np.arange(0.0, 360.0 - 1e-9, phi_step)
    ti, to, po = np.meshgrid(np.asarray(theta_i, float), theta_o, phi_o, indexing="ij")
    # θo = 0 is one direction: keep a single azimuth there
    keep = (to > 0) | (po == 0)
    return _make(
        ti[keep],
        0.0,
        to[keep],
        po[keep],
        kind="hemisphere",
        theta_i=list(map(float, theta_i)),
        theta_step=theta_step,
        phi_step=phi_step,
        theta_max=theta_max,
    )


def _random_directions(rng, n, distribution):
    u1, u2 = rng.random(n), rng.random(n)
    if distribution == "uniform":  # uniform in solid angle: cos θ ~ U(0, 1)
        cos_theta = u1
    elif distribution == "cosine":  # density ∝ cos θ: cos²θ ~ U(0, 1)
        cos_theta = np.sqrt(u1)
    else:
        raise ValueError(f"unknown distribution {distribution!r}: use 'uniform' or 'cosine'")
    return np.rad2deg(np.arccos(cos_theta)), 360.0 * u2


def random(n: int = 2000, distribution: str = "uniform", seed: int = 0) -> Design:
    """``n`` independent random (ωi, ωo) pairs, uniform in solid angle or cosine-weighted."""
    if n < 1:
        raise ValueError(f"a random design needs n ≥ 1 samples, not {n}")
    rng = np.random.default_rng(seed)
    theta_i, phi_i = _random_directions(rng, n, distribution)
    theta_o, phi_o = _random_directions(rng, n, distribution)
    return _make(theta_i, phi_i, theta_o, phi_o, kind="random", n=n, distribution=distribution, seed=seed)


def rusinkiewicz(n_theta_h: int = 45, n_theta_d: int = 45, n_phi_d: int = 90) -> Design:
    """A MERL-like grid in Rusinkiewicz angles (θh, θd, φd), φh = 0.

    As in MERL, θh is sampled non-linearly, θh = 90° · (i/n)², dense near the
    specular peak; θd uniform in [0, 90); φd uniform in [0, 180) (reciprocity
    covers the rest).  Pairs with either direction below the horizon are dropped.
    Matusik et al. 2003, "A data-driven reflectance model".
    """
    theta_h = 90.0 * ((np.arange(n_theta_h) + 0.5) / n_theta_h) ** 2
    theta_d = 90.0 * (np.arange(n_theta_d) + 0.5) / n_theta_d
    phi_d = 180.0 * np.arange(n_phi_d) / n_phi_d
    th, td, pd = (np.deg2rad(a).ravel() for a in np.meshgrid(theta_h, theta_d, phi_d, indexing="ij"))
    d = unit_vectors(td, pd)
    # ωi: d rotated by θh about Y (φh = 0); ωo its mirror about h
    wi = np.stack(
        [np.cos(th) * d[:, 0] + np.sin(th) * d[:, 2], d[:, 1], -np.sin(th) * d[:, 0] + np.cos(th) * d[:, 2]], axis=-1
    )
    h = np.stack([np.sin(th), np.zeros_like(th), np.cos(th)], axis=-1)
    wo = 2.0 * np.sum(wi * h, axis=-1, keepdims=True) * h - wi
    keep = (wi[:, 2] > 1e-9) & (wo[:, 2] > 1e-9)
    wi, wo = wi[keep], wo[keep]
    angles = lambda w: (
        np.rad2deg(np.arccos(np.clip(w[:, 2], -1, 1))),  # noqa: E731
        np.mod(np.rad2deg(np.arctan2(w[:, 1], w[:, 0])), 360.0),
    )
    (theta_i, phi_i), (theta_o, phi_o) = angles(wi), angles(wo)
    return _make(
        theta_i, phi_i, theta_o, phi_o, kind="rusinkiewicz", n_theta_h=n_theta_h, n_theta_d=n_theta_d, n_phi_d=n_phi_d
    )


DESIGNS = {"in_plane": in_plane, "hemisphere": hemisphere, "random": random, "rusinkiewicz": rusinkiewicz}


def make_design(kind: str, **options) -> Design:
    """A design by name (``in_plane``, ``hemisphere``, ``random``, ``rusinkiewicz``)
    with its options; ``theta_max`` and ``retro_hole`` apply to every kind."""
    if kind not in DESIGNS:
        raise ValueError(f"unknown design {kind!r}; designs: {', '.join(DESIGNS)}")
    theta_max = options.pop("theta_max", None)
    retro_hole = options.pop("retro_hole", None)
    factory = DESIGNS[kind]
    if theta_max is not None and kind in ("in_plane", "hemisphere"):
        options["theta_max"] = theta_max
    try:
        design = factory(**options)
    except TypeError as error:
        raise ValueError(f"design {kind}: {error}") from None
    design = design.limited(theta_max, retro_hole)
    if len(design) == 0:
        raise ValueError(f"design {kind} has no samples left after the angular limits")
    return design
