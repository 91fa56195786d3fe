import jax.numpy as jnp
import numpy as np
import pytest

from brdffit import geometry


def test_direction_and_angles_round_trip(rng):
    theta = rng.uniform(0, np.pi, 1000)
    phi = rng.uniform(-np.pi + 1e-9, np.pi, 1000)
    v = geometry.direction(theta, phi)
    np.testing.assert_allclose(np.linalg.norm(np.asarray(v), axis=-1), 1.0, rtol=1e-15)
    t, p = geometry.spherical_angles(v)
    np.testing.assert_allclose(np.asarray(t), theta, atol=1e-12)
    np.testing.assert_allclose(np.asarray(p), phi, atol=1e-9)


def test_conventions_of_the_frame():
    # θ from +z, φ from +x towards +y
    np.testing.assert_allclose(np.asarray(geometry.direction(np.pi / 2, np.pi / 2)), [0, 1, 0], atol=1e-16)
    wi, wo = geometry.directions_from_degrees(30, 0, 30, 180)
    np.testing.assert_allclose(np.asarray(geometry.half_vector(wi, wo)), [0, 0, 1], atol=1e-15)
    np.testing.assert_allclose(np.asarray(geometry.reflect(wi, jnp.array([0.0, 0, 1]))), np.asarray(wo), atol=1e-15)


def test_rusinkiewicz_round_trip(rng):
    theta_h = rng.uniform(0, np.pi / 2 - 0.05, 500)
    theta_d = rng.uniform(0, np.pi / 2 - 0.05, 500)
    phi_d = rng.uniform(-np.pi + 0.01, np.pi - 0.01, 500)
    phi_h = rng.uniform(-np.pi + 0.01, np.pi - 0.01, 500)
    wi, wo = geometry.rusinkiewicz_to_directions(theta_h, theta_d, phi_d, phi_h)
    np.testing.assert_allclose(
        np.asarray(geometry.half_vector(wi, wo)), np.asarray(geometry.direction(theta_h, phi_h)), atol=1e-12
    )
    # θd is the angle between ωi and h
    np.testing.assert_allclose(
        np.arccos(np.sum(np.asarray(wi) * np.asarray(geometry.half_vector(wi, wo)), -1)), theta_d, atol=1e-7
    )
    back = geometry.directions_to_rusinkiewicz(wi, wo)
    for got, expected in zip(back, (theta_h, phi_h, theta_d, phi_d)):
        np.testing.assert_allclose(np.asarray(got), expected, atol=1e-7)


def test_normalize_is_safe_at_zero():
    import jax

    v = jnp.zeros(3)
    assert np.all(np.isfinite(np.asarray(geometry.normalize(v))))
    g = jax.grad(lambda x: geometry.normalize(x)[0])(v)
    assert np.all(np.isfinite(np.asarray(g)))
    assert float(geometry.safe_norm(v)) == 0.0
    assert pytest.approx(5.0) == float(geometry.safe_norm(jnp.array([3.0, 4.0, 0.0])))
