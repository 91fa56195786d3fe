"""Quadrature over outgoing directions through the half vector, in numpy: sharp lobes get their nodes.

An integral over outgoing directions ωo at a fixed incidence ωi is written
as one over half vectors h (Torrance & Sparrow 1967; Walter, Marschner, Li
& Torrance 2007, "Microfacet models for refraction through rough surfaces",
eq. 14):

    ωo = 2 (ωi·h) h − ωi,        dωo = 4 |ωi·h| dω_h.

A specular lobe of width σ around the mirror direction is a cap of width
about σ around N in h, at every incidence, so a rule graded towards θh = 0
resolves it where a grid over ωo would step over it.  The rule over h is a
product: nodes in θh with weights (Gauss–Legendre, the caller's layout)
times ``n_phi`` midpoint azimuths, with dω_h = w_θ sin θh Δφ.  Nodes whose
ωo lies below the horizon stay in the rule; the callers give them weight 0.
"""

from __future__ import annotations

import numpy as np

from ._angles import unit_vectors


def gauss_legendre(a: float, b: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The n-point Gauss–Legendre nodes and weights on [a, b]: x ↦ a + (b − a)(x + 1)/2."""
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (b - a) * (x + 1.0) + a, 0.5 * (b - a) * w


def squared_gauss_legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    """θh and weights on [0, π/2]: Gauss–Legendre in u on [0, 1] with θh = (π/2) u², dθh = π u du.

    Squaring the nodes crowds them towards θh = 0, where the narrow lobes are
    (MERL's θh axis is graded the same way; Matusik et al. 2003).
    """
    u, w = gauss_legendre(0.0, 1.0, n)
    return 0.5 * np.pi * u**2, w * np.pi * u


def half_vector_nodes(theta_h: np.ndarray, w_theta: np.ndarray, n_phi: int) -> tuple[np.ndarray, np.ndarray]:
    """(h (N, 3), dω_h (N,)): the rule (``theta_h``, ``w_theta``) × ``n_phi`` midpoint azimuths, θh-major.

    φh = (k + ½) 2π/n_phi and dω_h = w_θ sin θh · 2π/n_phi.
    """
    phi_h = (np.arange(n_phi) + 0.5) * 2.0 * np.pi / n_phi
    th, ph = (a.ravel() for a in np.meshgrid(theta_h, phi_h, indexing="ij"))
    dw_h = np.repeat(w_theta, n_phi) * np.sin(th) * (2.0 * np.pi / n_phi)
    return unit_vectors(th, ph), dw_h


def reflected(wi: np.ndarray, h: np.ndarray, dw_h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(ωo (N, 3), dωo (N,)) for one incidence ``wi`` (3,): ωo = 2 (ωi·h) h − ωi, dωo = 4 |ωi·h| dω_h."""
    cos_ih = h @ wi
    return 2.0 * cos_ih[:, None] * h - wi, 4.0 * np.abs(cos_ih) * dw_h


def albedo_quadrature(theta_i, n_theta: int = 256, n_phi: int = 128) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Per incidence θi (radians, φi = 0): (ωi (3,), ωo (N, 3), weight (N,)) with ρ(θi) ≈ Σ weight · f_r(ωi, ωo).

    The directional albedo ρ(ωi) = ∫ f_r(ωi, ωo) cos θo dωo by ``squared_gauss_legendre`` (``n_theta``) in
    θh × ``n_phi`` azimuths: weight = dωo · max(cos θo, 0), so the nodes below the horizon count 0.
    The rule of ``brdffit.directional_albedo`` and of the energy check in ``brdffit/report/validity.py``.
    """
    h, dw_h = half_vector_nodes(*squared_gauss_legendre(n_theta), n_phi)
    out = []
    for t in np.atleast_1d(np.asarray(theta_i, float)):
        wi = unit_vectors(t, 0.0)
        wo, dw_o = reflected(wi, h, dw_h)
        out.append((wi, wo, dw_o * np.clip(wo[:, 2], 0.0, None)))
    return out
