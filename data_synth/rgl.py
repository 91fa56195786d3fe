"""RGL ``.bsdf`` files of a known microfacet material (anisotropic GGX), for tests and examples.

The recipe of Mitsuba's ``measured`` format (``brdffit/io/rgl.py``), as
Falcor's virtual acquisition (``RGLAcquisition``) fills it: the NDF D and
projected area σ(ωi) = cos θi (1 + Λ(ωi)) tabulated on the unit square
(θ = u²π/2, φ = (2u − 1)π), the visible-normal density ⟨ωi, ωm⟩₊ D(ωm)/σ(ωi)
times the square's Jacobian 2π² u sin θm per incidence, and at every node s
of the sample square the reflectance R = F · G1(ωo) for the ωo that the
file's own VNDF warp gives s (so that R·D/(4σ) is f_r cos θo with the
separable Smith G2).  Real RGL files hold measurements; these hold a truth.
"""

from __future__ import annotations

import numpy as np

from brdffit._angles import unit_vectors
from brdffit.io.rgl import Marginal2D, u_to_phi, u_to_theta, write_tensor_file


def ggx_ndf(m, alpha_x, alpha_y):
    """Anisotropic GGX D(ωm) (Walter et al. 2007; Heitz 2014), 0 below the surface."""
    cos = m[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        slope = (m[..., 0] / alpha_x) ** 2 + (m[..., 1] / alpha_y) ** 2
        d = 1.0 / (np.pi * alpha_x * alpha_y * (slope + cos**2) ** 2)
    return np.where(cos > 0, d, 0.0)


def ggx_lambda(w, alpha_x, alpha_y):
    """Smith Λ(ω) of anisotropic GGX (Heitz 2014, eq. 86)."""
    cos2 = np.maximum(w[..., 2] ** 2, 1e-300)
    tan2 = ((alpha_x * w[..., 0]) ** 2 + (alpha_y * w[..., 1]) ** 2) / cos2
    return 0.5 * (np.sqrt(1.0 + tan2) - 1.0)


def ggx_brdf(wi, wo, alpha_x, alpha_y, reflectance):
    """f_r (n, channels) = F D G1(ωi) G1(ωo) / (4 cos θi cos θo), with F = ``reflectance`` per channel."""
    m = wi + wo
    m = m / np.linalg.norm(m, axis=-1, keepdims=True)
    g = 1.0 / ((1.0 + ggx_lambda(wi, alpha_x, alpha_y)) * (1.0 + ggx_lambda(wo, alpha_x, alpha_y)))
    f = ggx_ndf(m, alpha_x, alpha_y) * g / (4.0 * wi[..., 2] * wo[..., 2])
    valid = (wi[..., 2] > 0) & (wo[..., 2] > 0)
    return np.where(valid, f, 0.0)[..., None] * np.asarray(reflectance, float)


def ggx_fields(
    alpha_x=0.3,
    alpha_y=None,
    reflectance=(0.9, 0.6, 0.3),
    wavelengths=None,
    theta_i=None,
    phi_i=None,
    ndf_size=(2, 64),
    vndf_size=(64, 64),
    table_size=32,
):
    """The fields of an RGL file of GGX (α = ``alpha_x``, ``alpha_y``; isotropic when ``alpha_y`` is None).

    ``reflectance``: F per RGB channel, or with ``wavelengths`` (nm) per wavelength.
    """
    alpha_y = alpha_x if alpha_y is None else alpha_y
    isotropic = alpha_x == alpha_y
    theta_i = np.linspace(0.0, 0.98 * np.pi / 2, 7) if theta_i is None else np.asarray(theta_i, float)
    phi_i = (np.zeros(1) if isotropic else np.linspace(-np.pi, np.pi, 9)) if phi_i is None else np.asarray(phi_i)
    n_phi, n_theta = ndf_size if isotropic else (max(ndf_size[0], 33), ndf_size[1])
    uy, ux = np.meshgrid(np.linspace(0, 1, n_phi), np.linspace(0, 1, n_theta), indexing="ij")
    w = unit_vectors(u_to_theta(ux), u_to_phi(uy))
    ndf = ggx_ndf(w, alpha_x, alpha_y)
    sigma = w[..., 2] * (1.0 + ggx_lambda(w, alpha_x, alpha_y))
    # at grazing incidence σ → the projected length of the slope distribution, σ(θ = 90°) = α(φ)/2
    grazing = w[..., 2] < 1e-7
    sigma[grazing] = 0.5 * np.hypot(alpha_x * np.cos(u_to_phi(uy)), alpha_y * np.sin(u_to_phi(uy)))[grazing]
    height, width = vndf_size
    vy, vx = np.meshgrid(np.linspace(0, 1, height), np.linspace(0, 1, width), indexing="ij")
    vndf = np.zeros((len(phi_i), len(theta_i), height, width))
    for a, phi in enumerate(phi_i):
        for b, theta in enumerate(theta_i):
            wi = unit_vectors(np.array(theta), np.array(phi))
            m = unit_vectors(u_to_theta(vx), u_to_phi(vy) + (phi if isotropic else 0.0))
            visible = np.maximum(m @ wi, 0.0) * ggx_ndf(m, alpha_x, alpha_y)
            sig = wi[2] * (1.0 + ggx_lambda(wi, alpha_x, alpha_y))
            vndf[a, b] = visible / sig * 2.0 * np.pi**2 * vx * np.sin(u_to_theta(vx))
    warp = Marginal2D(vndf.astype(np.float32), (phi_i.astype(np.float32), theta_i.astype(np.float32)))
    reflectance = np.asarray(reflectance, float)
    nodes = np.linspace(0, 1, table_size)
    sy, sx = np.meshgrid(nodes, nodes, indexing="ij")
    s = np.stack([sx.ravel(), sy.ravel()], axis=-1)
    table = np.zeros((len(phi_i), len(theta_i), len(reflectance), table_size, table_size))
    for a, phi in enumerate(phi_i):
        for b, theta in enumerate(theta_i):
            u_m = warp.sample(s, (np.full(len(s), phi), np.full(len(s), theta)))
            m = unit_vectors(u_to_theta(u_m[:, 0]), u_to_phi(u_m[:, 1]) + (phi if isotropic else 0.0))
            wi = unit_vectors(np.array(theta), np.array(phi))
            wo = 2.0 * (m @ wi)[:, None] * m - wi
            g1 = np.where(wo[:, 2] > 0, 1.0 / (1.0 + ggx_lambda(wo, alpha_x, alpha_y)), 0.0)
            table[a, b] = (g1[:, None] * reflectance).T.reshape(len(reflectance), table_size, table_size)
    fields = {
        "description": f"GGX alpha=({alpha_x}, {alpha_y}), written by data_synth.rgl",
        "jacobian": np.array([1], np.uint8),
        "theta_i": theta_i.astype(np.float32),
        "phi_i": phi_i.astype(np.float32),
        "ndf": ndf.astype(np.float32),
        "sigma": sigma.astype(np.float32),
        "vndf": vndf.astype(np.float32),
        "luminance": (table.mean(axis=2) + 1e-3).astype(np.float32),
    }
    if wavelengths is None:
        fields["rgb"] = table.astype(np.float32)
    else:
        fields["wavelengths"] = np.asarray(wavelengths, np.float32)
        fields["spectra"] = table.astype(np.float32)
    return fields


def write_ggx(path, *, overwrite=False, **settings):
    """Write ``ggx_fields(**settings)`` as an RGL ``.bsdf`` file; the path."""
    return write_tensor_file(path, ggx_fields(**settings), overwrite=overwrite)
