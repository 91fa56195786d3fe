"""The half-vector quadrature of ``brdffit._quadrature`` against integrals known in closed form."""

from __future__ import annotations

import numpy as np

from brdffit._quadrature import albedo_quadrature, gauss_legendre, half_vector_nodes, reflected, squared_gauss_legendre


def test_the_rules_integrate_the_hemisphere():
    # ∫ sin θ dθ over [0, π/2] = 1, and ∫ dω_h over the hemisphere = 2π
    theta, weight = squared_gauss_legendre(32)
    assert abs(np.sum(weight * np.sin(theta)) - 1.0) < 1e-13
    h, dw_h = half_vector_nodes(*gauss_legendre(0.0, np.pi / 2, 16), n_phi=12)
    assert h.shape == (16 * 12, 3) and abs(np.sum(dw_h) - 2.0 * np.pi) < 1e-12
    np.testing.assert_allclose(np.linalg.norm(h, axis=1), 1.0, rtol=1e-15)


def test_reflection_mirrors_about_the_half_vector():
    h, dw_h = half_vector_nodes(*gauss_legendre(0.0, np.pi / 2, 8), n_phi=8)
    wi = np.array([np.sin(0.7), 0.0, np.cos(0.7)])
    wo, dw_o = reflected(wi, h, dw_h)
    np.testing.assert_allclose(np.linalg.norm(wo, axis=1), 1.0, rtol=1e-14)
    np.testing.assert_allclose(wo + wi, 2.0 * (h @ wi)[:, None] * h, atol=1e-15)
    np.testing.assert_allclose(dw_o, 4.0 * np.abs(h @ wi) * dw_h, rtol=1e-15)


def test_a_lambertian_surface_has_albedo_one():
    # f_r = 1/π: ρ = ∫ cos θo dωo / π = 1 at every incidence
    for _, _, weight in albedo_quadrature(np.radians([0.0, 30.0, 60.0, 85.0])):
        assert abs(np.sum(weight) / np.pi - 1.0) < 1e-4
