"""The textbook formulas as the project's source text writes them: ``brdffit.seed``.

brdffit began from one text, the "microfacet distribution" section of the
encyclopedia article *Specular highlight* (Wikipedia), which lists the
specular terms k_spec (and k_diff) of Phong (Phong 1975), Blinn–Phong
(Blinn 1977), a Gaussian (Blinn 1977), Beckmann (Beckmann & Spizzichino
1963), Heidrich–Seidel's anisotropic distribution (Heidrich & Seidel 1998),
Ward's anisotropic model (Ward 1992) and Cook–Torrance (Cook & Torrance
1982, with Schlick's 1994 Fresnel approximation).  The functions here write
those formulas exactly as the text does: they take an explicit normal N (the
text's worked examples use N = +y) and return k_spec / k_diff without the
normalisation that the registered models add.

They exist so the text's worked numbers can be reproduced from the public
API, and so each registered model (``brdffit.models``) can be tested
against the formula it comes from (``tests/unit/test_seed.py``).  Where the
text is wrong (a dropped sign in the Phong example, a rounded half vector),
the function follows the primary source and its docstring says so.
"""

from __future__ import annotations

import jax.numpy as jnp

from ..geometry import dot, normalize, reflect
from ._safe import positive_power, safe_sqrt
from .beckmann import beckmann_ndf
from .cook_torrance import schlick_fresnel, vcavity_g


def phong_kspec(light, view, normal, n):
    """k_spec = max(0, R·V)^n with R = 2(N·L)N − L.

    The seed's worked example writes R = E − 2N(N·E) and then drops the
    sign; the mirror reflection is R = 2N(N·E) − E (and (L·R_E) = (V·R_L)).
    """
    return positive_power(dot(reflect(light, normal), view), n)


def blinn_phong_kspec(light, view, normal, n, normalize_half=True):
    """k_spec = max(0, N·H)^n with H = (L + V)/|L + V|, or H = (L + V)/2 when not normalised.

    The seed's second example uses the unnormalised H = (L + V)/2.
    """
    half = light + view
    half = normalize(half) if normalize_half else half / 2.0
    return positive_power(dot(normal, half), n)


def gaussian_kspec(light, view, normal, m):
    """k_spec = exp(−(∠(N, H)/m)²)."""
    h = normalize(light + view)
    angle = jnp.arccos(jnp.clip(dot(normal, h), -1.0, 1.0))
    return jnp.exp(-((angle / m) ** 2))


def beckmann_kspec(light, view, normal, sigma):
    """k_spec = exp(−tan²α/σ²) / (π σ² cos⁴α), α = arccos(N·H)."""
    return beckmann_ndf(dot(normal, normalize(light + view)), sigma)


def heidrich_seidel_frame(light, normal, thread):
    """The seed's T, P and R for thread direction D (its explicit construction).

    T = normalise(D − (D·N) N); P = normalise(L − (L·T) T); R = normalise(−L + 2 (L·P) P).
    """
    tangent = normalize(thread - dot(thread, normal)[..., None] * normal)
    fibre_normal = normalize(light - dot(light, tangent)[..., None] * tangent)
    reflected = normalize(-light + 2.0 * dot(light, fibre_normal)[..., None] * fibre_normal)
    return tangent, fibre_normal, reflected


def heidrich_seidel_kdiff(light, normal, thread):
    """k_diff = L·P = sqrt(1 − (L·T)²)."""
    tangent = normalize(thread - dot(thread, normal)[..., None] * normal)
    return safe_sqrt(1.0 - dot(light, tangent) ** 2)


def heidrich_seidel_kspec(light, view, normal, thread, s):
    """k_spec = (sqrt(1 − (L·T)²) sqrt(1 − (V·T)²) − (L·T)(V·T))^s, the seed's optimised form.

    Zero unless 0 < N·V, 0 < P·V and 0 < R·V (the seed's condition list,
    lost in extraction; restored from Heidrich & Seidel 1999).
    """
    tangent, fibre_normal, _ = heidrich_seidel_frame(light, normal, thread)
    cos_lt = dot(light, tangent)
    cos_vt = dot(view, tangent)
    base = safe_sqrt(1.0 - cos_lt**2) * safe_sqrt(1.0 - cos_vt**2) - cos_lt * cos_vt
    conditions = (dot(normal, view) > 0) & (dot(fibre_normal, view) > 0)
    return jnp.where(conditions, positive_power(base, s), 0.0)


def heidrich_seidel_kspec_explicit(light, view, normal, thread, s):
    """k_spec = max(0, V·R)^s with the seed's explicit P and R.

    Equal to the optimised form exactly when V lies in the plane of L and T,
    where the fibre normal facing L is also the one that maximises V·R.  In
    general the optimised form is the maximum of (V·R)^s over all fibre
    normals (the seed's "= … =" derivation assumes that choice).
    """
    _, _, reflected = heidrich_seidel_frame(light, normal, thread)
    return positive_power(dot(view, reflected), s)


def ward_kspec(light, view, normal, tangent_x, tangent_y, alpha_x, alpha_y, rho_s=1.0):
    """The seed's Ward term, a near-peak approximation of Ward 1992:

    k_spec = ρs / sqrt((N·L)(N·V)) · (N·L)/(4π αx αy) · exp[−2((H·X/αx)² + (H·Y/αy)²)/(1 + H·N)].

    The factor N·L turns the BRDF into reflected radiance per irradiance;
    the exponent equals −tan²θh(…) only as H → N (for unit H,
    (hx² + hy²)/hz² = (1 − hz)(1 + hz)/hz², versus 2(1 − hz)).  The seed's
    "zero if N·L < 0 or N·V < 0" clause was cut off; it is restored here.
    The registered ``ward`` model uses the exact form (Walter 2005).
    """
    h = normalize(light + view)
    cos_i = dot(normal, light)
    cos_o = dot(normal, view)
    valid = (cos_i > 0) & (cos_o > 0)
    safe_i = jnp.where(valid, cos_i, 1.0)
    safe_o = jnp.where(valid, cos_o, 1.0)
    exponent = -2.0 * ((dot(h, tangent_x) / alpha_x) ** 2 + (dot(h, tangent_y) / alpha_y) ** 2)
    exponent = exponent / (1.0 + dot(h, normal))
    value = rho_s / jnp.sqrt(safe_i * safe_o) * safe_i / (4.0 * jnp.pi * alpha_x * alpha_y)
    return jnp.where(valid, value * jnp.exp(exponent), 0.0)


def cook_torrance_kspec(light, view, normal, sigma, f0):
    """The seed's k_spec = F/π · D G / ((V·N)(N·L)), F Schlick, D Beckmann, G V-cavity."""
    h = normalize(light + view)
    cos_h = dot(normal, h)
    cos_i = dot(normal, light)
    cos_o = dot(normal, view)
    cos_vh = dot(view, h)
    valid = (cos_i > 0) & (cos_o > 0)
    safe_i = jnp.where(valid, cos_i, 1.0)
    safe_o = jnp.where(valid, cos_o, 1.0)
    g = vcavity_g(cos_h, safe_i, safe_o, cos_vh)
    value = schlick_fresnel(cos_vh, f0) / jnp.pi * beckmann_ndf(cos_h, sigma) * g / (safe_o * safe_i)
    return jnp.where(valid, value, 0.0)
