"""GGX / Trowbridge–Reitz distribution (isotropic and anisotropic) with Smith masking."""

from __future__ import annotations

import jax.numpy as jnp

from ..geometry import clamp_cosine, half_vector
from .beckmann import smith_g2


def ggx_aniso_ndf(h, alpha_x, alpha_y):
    """Anisotropic GGX NDF D(h) = 1 / (π αx αy ((hx/αx)² + (hy/αy)² + hz²)²).

    ∫ D(h) (N·h) dω_h = 1.  Heitz 2014, eq. 85; Burley 2012.
    """
    scaled = (h[..., 0] / alpha_x) ** 2 + (h[..., 1] / alpha_y) ** 2 + h[..., 2] ** 2
    return 1.0 / (jnp.pi * alpha_x * alpha_y * scaled**2)


def ggx_ndf(cos_theta_h, alpha):
    """Isotropic GGX NDF D(h) = α² / (π (cos²θh (α² − 1) + 1)²).

    Trowbridge & Reitz 1975; Walter et al. 2007, eq. 33.
    """
    cos2 = cos_theta_h**2
    alpha2 = alpha**2
    return alpha2 / (jnp.pi * (cos2 * (alpha2 - 1.0) + 1.0) ** 2)


def ggx_aniso_lambda(w, alpha_x, alpha_y):
    """Smith Λ for anisotropic GGX: (−1 + sqrt(1 + (αx² wx² + αy² wy²)/wz²)) / 2.

    Heitz 2014, eq. 86.  With αx = αy = α this is Walter et al. 2007, eq. 34.
    """
    cos_theta = clamp_cosine(w[..., 2])
    slope2 = ((alpha_x * w[..., 0]) ** 2 + (alpha_y * w[..., 1]) ** 2) / cos_theta**2
    return 0.5 * (jnp.sqrt(1.0 + slope2) - 1.0)


def ggx_lambda(cos_theta, alpha):
    """Smith Λ for isotropic GGX: (−1 + sqrt(1 + α² tan²θ)) / 2."""
    cos2 = clamp_cosine(cos_theta) ** 2
    return 0.5 * (jnp.sqrt(1.0 + alpha**2 * (1.0 - cos2) / cos2) - 1.0)


def ggx_g1(cos_theta, alpha):
    """Smith masking G1 = 1 / (1 + Λ) = 2 / (1 + sqrt(1 + α² tan²θ)) for GGX."""
    return 1.0 / (1.0 + ggx_lambda(cos_theta, alpha))


def ggx_aniso_lobe(wi, wo, alpha_x, alpha_y, masking="separable"):
    """Anisotropic GGX lobe S = D(H) G(L, V) / (4 (N·L)(N·V)), αx along X."""
    h = half_vector(wi, wo)
    cos_i = clamp_cosine(wi[..., 2])
    cos_o = clamp_cosine(wo[..., 2])
    g = smith_g2(ggx_aniso_lambda(wi, alpha_x, alpha_y), ggx_aniso_lambda(wo, alpha_x, alpha_y), masking)
    return ggx_aniso_ndf(h, alpha_x, alpha_y) * g / (4.0 * cos_i * cos_o)


def ggx_lobe(wi, wo, alpha, masking="separable"):
    """Isotropic GGX lobe S = D(H) G(L, V) / (4 (N·L)(N·V)) (Walter et al. 2007)."""
    h = half_vector(wi, wo)
    cos_i = clamp_cosine(wi[..., 2])
    cos_o = clamp_cosine(wo[..., 2])
    g = smith_g2(ggx_lambda(cos_i, alpha), ggx_lambda(cos_o, alpha), masking)
    return ggx_ndf(h[..., 2], alpha) * g / (4.0 * cos_i * cos_o)
