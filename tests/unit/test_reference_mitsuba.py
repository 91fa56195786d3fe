"""brdffit against an independent reference: Mitsuba 3.

Provenance: ``tests/data/mitsuba_reference.json`` was written by
``python tests/data/regen_mitsuba_reference.py`` with Mitsuba 3.9.1, variant
``scalar_rgb`` (float32).  It holds Mitsuba's ``MicrofacetDistribution.eval``
(Beckmann, GGX, anisotropic GGX), ``MicrofacetDistribution.smith_g1`` and the
``roughconductor`` BSDF's ``eval`` with ``material = "none"`` (Fresnel = 1).
The generator does not import brdffit and these tests do not import Mitsuba;
the JSON's ``"provenance"`` entry records the conventions.

Conventions: directions are local-frame vectors (N = +z; αx / Mitsuba's
``alpha_u`` along +x); their components are the exact float32 inputs Mitsuba
saw, so they are normalised here in float64.  ``"wi"`` points to the light
(brdffit's L; Mitsuba's ``eval`` argument ``wo`` in radiance mode), ``"wo"`` to
the viewer (brdffit's V; Mitsuba's ``si.wi``).  Mitsuba's ``eval`` is
f_r · cos θ of the light direction; ``"brdf"`` is that divided by the cosine.
Roughness values are taken as the float32 numbers Mitsuba used.

Tolerances:

* D, GGX G1 and the GGX BRDF: rtol 1e-5.  Mitsuba computes in float32
  (unit roundoff u = 2⁻²⁴ ≈ 6e-8) from identical inputs; the observed
  differences are below 7e-7 (GGX D, G1 and BRDF) and 1.6e-6 (Beckmann D).
  The Beckmann D has the float32 rounding of its exponent X = tan²θ/σ² on
  top (relative error ≈ X·u in exp(−X); observed ≤ 3.1·u·(1 + X)), so its
  tolerance is 1e-5 + 4·u·X.
* Beckmann G1: Mitsuba uses Walter et al.'s rational approximation (stated
  "<0.35% rel. error" in mitsuba/render/microfacet.h) while brdffit's is the
  exact erfc form, so rtol 5e-3; the Beckmann BRDF has two such factors,
  (1.005)² − 1 ≈ 1e-2 (observed: 0.31% for G1, 0.61% for the BRDF).  A
  second test divides the approximation out (reimplemented here from
  Mitsuba's formula) and holds the rest to 1e-5 + 8·u·X.
* Where Mitsuba returns exactly 0 it has flushed D · cos θm ≤ 1e-20 (or
  float32 underflow); brdffit must then be below that cut-off too.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import brdffit
from brdffit import models

DATA = Path(__file__).resolve().parent.parent / "data" / "mitsuba_reference.json"
U32 = 2.0**-24  # float32 unit roundoff
RTOL = 1e-5
RTOL_BECKMANN_G1 = 5e-3
RTOL_BECKMANN_BRDF = 1e-2
MITSUBA_FLUSH = 1e-20  # microfacet.h: D is set to 0 where D · cos θm <= 1e-20


@pytest.fixture(scope="module")
def ref():
    with DATA.open(encoding="utf-8") as handle:
        return json.load(handle)


def unit(vectors) -> np.ndarray:
    v = np.asarray(vectors, dtype=np.float64)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def angles_deg(vectors):
    """(θ, φ) in degrees of local-frame vectors (θ from +z, φ from +x towards +y)."""
    v = unit(vectors)
    return np.degrees(np.arccos(np.clip(v[..., 2], -1.0, 1.0))), np.degrees(np.arctan2(v[..., 1], v[..., 0]))


def f64(x):
    return jnp.asarray(x, dtype=jnp.float64)


def assert_close(got, expected, rtol, what):
    got = np.asarray(got, dtype=np.float64)
    expected = np.asarray(expected, dtype=np.float64)
    rtol = np.broadcast_to(rtol, expected.shape)
    err = np.abs(got - expected) / np.abs(expected)
    bad = ~(err <= rtol)
    assert not bad.any(), (
        f"{what}: {bad.sum()} of {bad.size} differ; worst rel {err.max():.3g} "
        f"at {int(err.argmax())} (brdffit {got[err.argmax()]!r}, Mitsuba {expected[err.argmax()]!r})"
    )


def test_reference_provenance(ref):
    prov = ref["provenance"]
    assert prov["variant"] == "scalar_rgb"
    assert prov["mitsuba_version"].startswith("3.")
    assert prov["command"] == "python tests/data/regen_mitsuba_reference.py"
    # brdffit's default masking is separable, as Mitsuba's G = G1(wi) G1(wo)
    for name in ("ggx", "ggx_aniso", "beckmann"):
        default = dict(models.LOBES[name].options)["masking"]
        assert models.get(name).option("masking", default) == "separable"


# ------------------------------------------------------------------ NDFs


def test_beckmann_ndf(ref):
    m = unit(ref["ndf"]["normals"])
    tan2 = (m[:, 0] ** 2 + m[:, 1] ** 2) / m[:, 2] ** 2
    checked = 0
    for case in ref["ndf"]["beckmann"]:
        sigma = case["alpha_float32"]
        expected = np.asarray(case["values"])
        with jax.enable_x64(True):
            got = np.asarray(models.beckmann_ndf(f64(m[:, 2]), f64(sigma)))
        flushed = expected == 0.0
        assert np.all(got[flushed] * m[flushed, 2] <= MITSUBA_FLUSH * (1 + RTOL)), (
            f"σ={sigma}: Mitsuba flushed a value brdffit finds large"
        )
        exponent = tan2[~flushed] / sigma**2
        assert_close(got[~flushed], expected[~flushed], RTOL + 4 * U32 * exponent, f"Beckmann D σ={sigma}")
        checked += int((~flushed).sum())
    assert checked >= 40


@pytest.mark.parametrize("index", range(4))
def test_ggx_ndf(ref, index):
    case = ref["ndf"]["ggx"][index]
    m = unit(ref["ndf"]["normals"])
    with jax.enable_x64(True):
        got = models.ggx_ndf(f64(m[:, 2]), f64(case["alpha_float32"]))
    assert_close(got, case["values"], RTOL, f"GGX D α={case['alpha']}")


@pytest.mark.parametrize("index", range(2))
def test_ggx_aniso_ndf(ref, index):
    case = ref["ndf"]["ggx_aniso"][index]
    m = unit(ref["ndf"]["normals"])
    with jax.enable_x64(True):
        got = models.ggx_aniso_ndf(f64(m), f64(case["alpha_u_float32"]), f64(case["alpha_v_float32"]))
    assert_close(got, case["values"], RTOL, f"anisotropic GGX D α=({case['alpha_u']}, {case['alpha_v']})")


def test_ggx_aniso_ndf_axis_convention(ref):
    """αx is along +x: swapping the roughnesses must not reproduce Mitsuba."""
    case = ref["ndf"]["ggx_aniso"][0]
    m = unit(ref["ndf"]["normals"])
    with jax.enable_x64(True):
        swapped = np.asarray(models.ggx_aniso_ndf(f64(m), f64(case["alpha_v_float32"]), f64(case["alpha_u_float32"])))
    assert np.max(np.abs(swapped / np.asarray(case["values"]) - 1.0)) > 0.1


# ------------------------------------------------------------------ Smith G1


def _g1_samples(case):
    v = unit([s["v"] for s in case["samples"]])
    m = unit([s["m"] for s in case["samples"]])
    assert np.all(np.sum(v * m, axis=-1) > 0)  # m is on v's side: G1 is not clipped
    return v, np.asarray([s["g1"] for s in case["samples"]])


def test_ggx_g1(ref):
    block = ref["smith_g1"]["ggx"]
    assert block["approximate_g1"] is False
    for case in block["cases"]:
        v, expected = _g1_samples(case)
        with jax.enable_x64(True):
            got = models.ggx_g1(f64(v[:, 2]), f64(case["alpha_float32"]))
        assert_close(got, expected, RTOL, f"GGX G1 α={case['alpha']}")


def test_ggx_aniso_g1(ref):
    for case in ref["smith_g1"]["ggx_aniso"]["cases"]:
        v, expected = _g1_samples(case)
        with jax.enable_x64(True):
            lam = models.ggx_aniso_lambda(f64(v), f64(case["alpha_u_float32"]), f64(case["alpha_v_float32"]))
            got = 1.0 / (1.0 + lam)
        assert_close(got, expected, RTOL, f"anisotropic GGX G1 α=({case['alpha_u']}, {case['alpha_v']})")


def test_beckmann_g1_against_mitsuba_approximation(ref):
    """Mitsuba's Beckmann G1 is a rational approximation (<0.35%): 0.5% here."""
    block = ref["smith_g1"]["beckmann"]
    assert block["approximate_g1"] is True
    for case in block["cases"]:
        v, expected = _g1_samples(case)
        with jax.enable_x64(True):
            got = models.beckmann_g1(f64(v[:, 2]), f64(case["alpha_float32"]))
        assert_close(got, expected, RTOL_BECKMANN_G1, f"Beckmann G1 σ={case['alpha']}")


# ------------------------------------------------------------------ full BRDF


def _params(kind, case):
    if kind == "ggx":
        p = {"alpha": case["alpha_float32"]}
    elif kind == "beckmann":
        p = {"sigma": case["alpha_float32"]}
    else:
        p = {"alpha_x": case["alpha_u_float32"], "alpha_y": case["alpha_v_float32"]}
    return {**p, "kd": 0.0, "ks": 1.0}


def _evaluate(kind, case):
    theta_i, phi_i = angles_deg([s["wi"] for s in case["samples"]])
    theta_o, phi_o = angles_deg([s["wo"] for s in case["samples"]])
    f = brdffit.evaluate(kind, _params(kind, case), theta_i, phi_i, theta_o, phi_o)
    return f, theta_i


def _label(case):
    return case.get("alpha", (case.get("alpha_u"), case.get("alpha_v")))


@pytest.mark.parametrize("kind", ["ggx", "ggx_aniso"])
def test_ggx_roughconductor(ref, kind):
    block = ref["roughconductor"][kind]
    assert block["approximate_g1"] is False
    for case in block["cases"]:
        f, _ = _evaluate(kind, case)
        expected = np.asarray([s["brdf"] for s in case["samples"]])
        assert np.all(expected > 0)
        assert_close(f, expected, RTOL, f"{kind} BRDF α={_label(case)}")


@pytest.mark.parametrize("kind", ["ggx", "ggx_aniso"])
def test_brdf_cos_matches_mitsuba_eval(ref, kind):
    """Mitsuba's eval is f_r · cos θ of the *light* direction (brdffit's θi)."""
    for case in ref["roughconductor"][kind]["cases"]:
        f, theta_i = _evaluate(kind, case)
        expected = [s["eval"] for s in case["samples"]]
        assert_close(brdffit.brdf_to_brdf_cos(f, theta_i), expected, RTOL, f"{kind} f·cos α={_label(case)}")


def _beckmann_cases(ref):
    block = ref["roughconductor"]["beckmann"]
    assert block["approximate_g1"] is True
    for case in block["cases"]:
        f, _ = _evaluate("beckmann", case)
        expected = np.asarray([s["brdf"] for s in case["samples"]])
        flushed = expected == 0.0
        yield case, f, expected, flushed


def test_beckmann_roughconductor(ref):
    """Two approximate G1 factors in Mitsuba: 1% (see the module docstring)."""
    checked = 0
    for case, f, expected, flushed in _beckmann_cases(ref):
        # Mitsuba flushed D: brdffit's lobe there is negligible
        assert np.all(f[flushed] <= 1e-18), f"σ={case['alpha']}: Mitsuba is 0 where brdffit is {f[flushed].max()}"
        assert_close(f[~flushed], expected[~flushed], RTOL_BECKMANN_BRDF, f"Beckmann BRDF σ={case['alpha']}")
        checked += int((~flushed).sum())
    assert checked >= 70


def _mitsuba_beckmann_g1(cos_theta, sigma):
    """Mitsuba 3's rational approximation of the Beckmann G1 (microfacet.h)."""
    tan_theta = np.sqrt(1.0 - cos_theta**2) / cos_theta
    # a = 1 / (σ tan θ), capped where Mitsuba returns 1 anyway (a ≥ 1.6, or θ = 0)
    a = np.minimum(1.6, 1.0 / (sigma * np.maximum(tan_theta, 1e-300)))
    approx = (3.535 * a + 2.181 * a * a) / (1.0 + 2.276 * a + 2.577 * a * a)
    return np.where(a >= 1.6, 1.0, approx)


def test_beckmann_roughconductor_approximation_divided_out(ref):
    """With Mitsuba's G1 approximation swapped in, the rest agrees to 1e-5."""
    for case, f, expected, flushed in _beckmann_cases(ref):
        sigma = case["alpha_float32"]
        cos_i = unit([s["wi"] for s in case["samples"]])[:, 2]
        cos_o = unit([s["wo"] for s in case["samples"]])[:, 2]
        with jax.enable_x64(True):
            exact = np.asarray(models.beckmann_g1(f64(cos_i), f64(sigma)) * models.beckmann_g1(f64(cos_o), f64(sigma)))
        approx = _mitsuba_beckmann_g1(cos_i, sigma) * _mitsuba_beckmann_g1(cos_o, sigma)
        corrected = f * approx / exact
        # 1e-5 plus the float32 exponent term as for D (X = tan²θh / σ² ≤ ~50
        # here), with 8·u·X rather than 4: Mitsuba also forms H = normalize(L + V)
        # in float32, which adds roundings to X (observed ≤ 4.7·u·X, 1.03e-5)
        wi = unit([s["wi"] for s in case["samples"]])
        h = unit(wi + unit([s["wo"] for s in case["samples"]]))
        exponent = (h[:, 0] ** 2 + h[:, 1] ** 2) / h[:, 2] ** 2 / sigma**2
        keep = ~flushed
        assert_close(
            corrected[keep],
            expected[keep],
            RTOL + 8 * U32 * exponent[keep],
            f"Beckmann BRDF / G-approx σ={case['alpha']}",
        )


def test_reference_is_not_trivially_symmetric(ref):
    """The stored pairs include off-plane and grazing geometry, as intended."""
    samples = ref["roughconductor"]["ggx"]["cases"][0]["samples"]
    theta_i, phi_i = angles_deg([s["wi"] for s in samples])
    theta_o, phi_o = angles_deg([s["wo"] for s in samples])
    dphi = np.mod(phi_o - phi_i, 360.0)
    assert np.sum(~np.isclose(dphi, 180.0, atol=1e-3) & ~np.isclose(dphi, 0.0, atol=1e-3) & (theta_i > 1)) >= 10
    assert max(theta_i.max(), theta_o.max()) >= 80.0 - 1e-3
    assert math.isclose(len(samples), 30, abs_tol=5)


def test_reference_distinguishes_masking(ref):
    """Mitsuba's G is separable: brdffit's height-correlated option must not match it."""
    case = ref["roughconductor"]["ggx"]["cases"][1]
    theta_i, phi_i = angles_deg([s["wi"] for s in case["samples"]])
    theta_o, phi_o = angles_deg([s["wo"] for s in case["samples"]])
    correlated = brdffit.evaluate(
        models.get("ggx", masking="correlated"), _params("ggx", case), theta_i, phi_i, theta_o, phi_o
    )
    expected = np.asarray([s["brdf"] for s in case["samples"]])
    assert np.max(np.abs(correlated / expected - 1.0)) > 0.05
