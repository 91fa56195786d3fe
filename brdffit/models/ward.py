"""Ward's anisotropic lobe (Walter 2005 form) and the seed's near-peak form."""

from __future__ import annotations

import jax.numpy as jnp

from ..geometry import clamp_cosine, half_vector


def ward_lobe(wi, wo, alpha_x, alpha_y):
    """Ward lobe S = exp(−((H·X/αx)² + (H·Y/αy)²)/(H·N)²) / (4π αx αy sqrt((N·L)(N·V))).

    Ward 1992, "Measuring and modeling anisotropic reflection", eq. 5a, as
    written by Walter 2005, "Notes on the Ward BRDF" (PCG-05-06).  The
    exponent is −tan²θh (cos²φh/αx² + sin²φh/αy²).  Its normalisation
    1/(4π αx αy) makes the albedo at normal incidence → 1 as α → 0; it is not
    bounded by 1 for rough lobes at grazing angles.
    """
    h = half_vector(wi, wo)
    cos_h = clamp_cosine(h[..., 2])
    exponent = ((h[..., 0] / alpha_x) ** 2 + (h[..., 1] / alpha_y) ** 2) / cos_h**2
    cos_i = clamp_cosine(wi[..., 2])
    cos_o = clamp_cosine(wo[..., 2])
    return jnp.exp(-exponent) / (4.0 * jnp.pi * alpha_x * alpha_y * jnp.sqrt(cos_i * cos_o))
