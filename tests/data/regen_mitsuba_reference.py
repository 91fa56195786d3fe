"""Regenerate ``tests/data/mitsuba_reference.json`` from Mitsuba 3.

Run from the repository root (Mitsuba 3 must be installed:
``pip install 'brdffit[reference]'``)::

    python tests/data/regen_mitsuba_reference.py

The output is an independent reference for ``tests/unit/test_reference_mitsuba.py``,
which only reads the JSON (the tests never import Mitsuba).  The script does
not import brdffit either; it checks Mitsuba against its own closed-form
formulas (numpy, float64) before writing anything.

What is stored, and the conventions
-----------------------------------
* Every direction is a local-frame vector (N = +z, X = +x, Y = +y) whose
  components are the float32 numbers Mitsuba was given, written exactly, so a
  float64 reimplementation sees the same input.  They are unit vectors to
  float32 precision; normalise them in float64 before use.
* Roughness values are stored as given (``alpha``) and as the float32 value
  Mitsuba actually used (``alpha_float32``).
* ``MicrofacetDistribution(type, alpha_u, alpha_v)``: ``alpha_u`` is the
  roughness along local +x, ``alpha_v`` along +y (``eval`` divides m.x by
  alpha_u).  Mitsuba's Beckmann ``alpha`` is the rms slope σ.
* ``BSDF.eval(ctx, si, wo)`` returns f_r · cos θ(wo) where ``wo`` is the
  argument and ``si.wi`` the other direction.  In radiance transport (the
  default ``BSDFContext`` mode, and the path tracer's emitter sampling:
  ``wo = si.to_local(ds.d)``), ``si.wi`` points towards the camera/viewer and
  the argument ``wo`` towards the light.  So here Mitsuba's ``wo`` argument
  is stored as ``"wi"`` (towards the light, brdffit's ωi = L) and ``si.wi``
  as ``"wo"`` (towards the viewer, brdffit's ωo = V); ``"eval"`` is Mitsuba's
  raw value, i.e. f_r · cos θ of ``"wi"`` (the light), and
  ``"brdf" = eval / cos θ("wi")``.  roughconductor computes
  F · D · G / (4 cos θ(si.wi)), so it is reciprocal and only this cosine
  depends on the naming.
* ``"material": "none"`` sets η = 0 + 1i, for which Mitsuba's
  ``fresnel_conductor`` is exactly 1 at every angle: the lobe is D G / (4 cos cos).
* ``G = smith_g1(wi, H) · smith_g1(wo, H)`` (separable Smith).  Mitsuba's GGX
  G1 is exact; its Beckmann G1 is the rational approximation that Walter et
  al. 2007 give after their eq. 27 ("<0.35% rel. error" in microfacet.h), so the
  Beckmann G1 and Beckmann BRDF entries are marked ``"approximate_g1": true``.
* ``eval`` does not depend on ``sample_visible`` (that flag only changes
  sampling and pdf); the default is stored for the record.
* Values Mitsuba flushes to 0 (``D · cos θm <= 1e-20`` or float32 underflow)
  are stored as 0.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import mitsuba as mi
import numpy as np

VARIANT = "scalar_rgb"
mi.set_variant(VARIANT)

OUTPUT = Path(__file__).resolve().with_name("mitsuba_reference.json")
COMMAND = "python tests/data/regen_mitsuba_reference.py"

NDF_ALPHAS = (0.05, 0.2, 0.5, 1.0)
NDF_ANISO = ((0.1, 0.4), (0.5, 0.2))
G1_ALPHAS = (0.05, 0.2, 0.5, 1.0)
BSDF_ALPHAS = (0.1, 0.3, 0.6)
BSDF_ANISO = ((0.1, 0.4),)

# microfacet normals (θ, φ) in degrees: θ = 0 once, two small θ (where the
# narrow Beckmann lobe is not yet flushed to zero), several θ at three φ, and
# one point in the third quadrant
NORMALS_DEG = (
    [(0.0, 0.0), (4.0, 0.0), (6.0, 120.0)]
    + [(theta, phi) for theta in (10.0, 25.0, 40.0, 55.0, 70.0, 80.0) for phi in (0.0, 37.0, 90.0)]
    + [(33.0, 200.0)]
)

# directions v for G1 (θ, φ) in degrees, and the light direction whose half
# vector with v is used as m (so v·m > 0)
G1_V_DEG = [
    (0.0, 0.0),
    (15.0, 0.0),
    (30.0, 45.0),
    (45.0, 90.0),
    (60.0, 10.0),
    (70.0, 135.0),
    (75.0, 250.0),
    (80.0, 0.0),
    (85.0, 300.0),
]
G1_PARTNER_DEG = (20.0, 180.0)

# (θ_light, φ_light, θ_view, φ_view) in degrees, brdffit's naming
PAIRS_DEG = [
    # in-plane mirror configurations
    (0.0, 0.0, 0.0, 0.0),
    (20.0, 0.0, 20.0, 180.0),
    (45.0, 0.0, 45.0, 180.0),
    (60.0, 0.0, 60.0, 180.0),
    (75.0, 0.0, 75.0, 180.0),
    (80.0, 0.0, 80.0, 180.0),
    # in-plane, off-specular (forward and backward)
    (30.0, 0.0, 10.0, 180.0),
    (30.0, 0.0, 50.0, 180.0),
    (45.0, 0.0, 30.0, 180.0),
    (60.0, 0.0, 0.0, 0.0),
    (30.0, 0.0, 30.0, 0.0),
    (60.0, 0.0, 40.0, 0.0),
    (80.0, 0.0, 60.0, 180.0),
    (10.0, 0.0, 80.0, 180.0),
    (78.0, 0.0, 80.0, 170.0),
    # off-plane
    (30.0, 0.0, 30.0, 90.0),
    (45.0, 0.0, 45.0, 135.0),
    (45.0, 0.0, 30.0, 225.0),
    (60.0, 20.0, 50.0, 250.0),
    (20.0, 45.0, 70.0, 270.0),
    (70.0, 10.0, 70.0, 100.0),
    (40.0, 300.0, 40.0, 60.0),
    (50.0, 0.0, 50.0, 160.0),
    (15.0, 120.0, 35.0, 330.0),
    (80.0, 0.0, 80.0, 90.0),
    (80.0, 45.0, 80.0, 200.0),
    (65.0, 200.0, 25.0, 30.0),
    (35.0, 60.0, 55.0, 250.0),
    (50.0, 90.0, 50.0, 270.0),
    (25.0, 330.0, 65.0, 140.0),
]


def f32(x: float) -> float:
    """The float32 number nearest to x, as a Python float (exact)."""
    return float(np.float32(x))


def direction(theta_deg: float, phi_deg: float) -> list[float]:
    """Local-frame unit vector, components rounded to float32."""
    t, p = math.radians(theta_deg), math.radians(phi_deg)
    return [f32(math.sin(t) * math.cos(p)), f32(math.sin(t) * math.sin(p)), f32(math.cos(t))]


def unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v)


def half_vector(a, b) -> list[float]:
    h = unit(unit(a) + unit(b))
    return [f32(c) for c in h]


def mitsuba_type(name: str):
    return {"beckmann": mi.MicrofacetType.Beckmann, "ggx": mi.MicrofacetType.GGX}[name]


# ---------------------------------------------------------------- closed forms
# Independent float64 formulas used only to sanity-check what Mitsuba returns.


def ggx_d(m, ax, ay):
    m = unit(m)
    return 1.0 / (math.pi * ax * ay * ((m[0] / ax) ** 2 + (m[1] / ay) ** 2 + m[2] ** 2) ** 2)


def beckmann_d(m, ax, ay):
    m = unit(m)
    return math.exp(-((m[0] / ax) ** 2 + (m[1] / ay) ** 2) / m[2] ** 2) / (math.pi * ax * ay * m[2] ** 4)


def ggx_g1(v, ax, ay):
    v = unit(v)
    t2 = ((ax * v[0]) ** 2 + (ay * v[1]) ** 2) / v[2] ** 2
    return 2.0 / (1.0 + math.sqrt(1.0 + t2))


def beckmann_g1_exact(v, ax, ay):
    v = unit(v)
    t2 = ((ax * v[0]) ** 2 + (ay * v[1]) ** 2) / v[2] ** 2
    if t2 == 0.0:
        return 1.0
    a = 1.0 / math.sqrt(t2)
    lam = 0.5 * (math.exp(-a * a) / (a * math.sqrt(math.pi)) - math.erfc(a))
    return 1.0 / (1.0 + lam)


def lobe(kind, wl, wv, ax, ay):
    h = unit(unit(wl) + unit(wv))
    d_fn, g_fn = (ggx_d, ggx_g1) if kind == "ggx" else (beckmann_d, beckmann_g1_exact)
    return d_fn(h, ax, ay) * g_fn(wl, ax, ay) * g_fn(wv, ax, ay) / (4.0 * unit(wl)[2] * unit(wv)[2])


def check(name, got, expected, rtol, floor=0.0):
    if expected <= floor and got <= floor:
        return
    rel = abs(got - expected) / abs(expected)
    if not rel <= rtol:
        sys.exit(f"sanity check failed: {name}: Mitsuba {got!r} vs closed form {expected!r} (rel {rel:.3g})")


# ---------------------------------------------------------------- Mitsuba calls


def ndf_values(kind, ax, ay, normals):
    distr = mitsuba_type(kind)
    d = mi.MicrofacetDistribution(distr, f32(ax), f32(ay))
    values = [float(d.eval(mi.Vector3f(*m))) for m in normals]
    again = [float(d.eval(mi.Vector3f(*m))) for m in normals]
    assert values == again, "MicrofacetDistribution.eval is not deterministic"
    ref = ggx_d if kind == "ggx" else beckmann_d
    for m, value in zip(normals, values):
        # float32 exponent rounding for Beckmann: allow 1e-6 per unit of the exponent
        x = ((m[0] / ax) ** 2 + (m[1] / ay) ** 2) / m[2] ** 2
        check(f"{kind} D α=({ax},{ay}) m={m}", value, ref(m, f32(ax), f32(ay)), 1e-5 + 1e-6 * x, floor=1e-20)
    return values


def g1_cases(kind):
    partner = direction(*G1_PARTNER_DEG)
    cases = []
    for alpha in G1_ALPHAS:
        d = mi.MicrofacetDistribution(mitsuba_type(kind), f32(alpha))
        samples = []
        for theta, phi in G1_V_DEG:
            v = direction(theta, phi)
            m = half_vector(v, partner)
            assert float(np.dot(unit(v), unit(m))) > 0.0
            g1 = float(d.smith_g1(mi.Vector3f(*v), mi.Vector3f(*m)))
            if kind == "ggx":
                check(f"GGX G1 α={alpha} v={v}", g1, ggx_g1(v, f32(alpha), f32(alpha)), 1e-5)
            else:
                check(f"Beckmann G1 α={alpha} v={v}", g1, beckmann_g1_exact(v, f32(alpha), f32(alpha)), 4e-3)
            samples.append({"v": v, "m": m, "g1": g1})
        cases.append({"alpha": alpha, "alpha_float32": f32(alpha), "samples": samples})
    return cases


def g1_aniso_cases():
    partner = direction(*G1_PARTNER_DEG)
    cases = []
    for ax, ay in NDF_ANISO:
        d = mi.MicrofacetDistribution(mi.MicrofacetType.GGX, f32(ax), f32(ay))
        samples = []
        for theta, phi in G1_V_DEG:
            v = direction(theta, phi)
            m = half_vector(v, partner)
            g1 = float(d.smith_g1(mi.Vector3f(*v), mi.Vector3f(*m)))
            check(f"GGX aniso G1 α=({ax},{ay}) v={v}", g1, ggx_g1(v, f32(ax), f32(ay)), 1e-5)
            samples.append({"v": v, "m": m, "g1": g1})
        cases.append(
            {
                "alpha_u": ax,
                "alpha_v": ay,
                "alpha_u_float32": f32(ax),
                "alpha_v_float32": f32(ay),
                "samples": samples,
            }
        )
    return cases


def make_bsdf(kind, ax, ay):
    spec = {"type": "roughconductor", "distribution": kind, "material": "none"}
    if ax == ay:
        spec["alpha"] = ax
    else:
        spec["alpha_u"], spec["alpha_v"] = ax, ay
    return mi.load_dict(spec)


def bsdf_eval(bsdf, toward_viewer, toward_light):
    """Mitsuba's f_r · cos θ(toward_light) in radiance mode."""
    si = mi.SurfaceInteraction3f()
    si.sh_frame = mi.Frame3f(mi.Vector3f(0.0, 0.0, 1.0))
    si.wi = mi.Vector3f(*toward_viewer)
    ctx = mi.BSDFContext()  # TransportMode.Radiance, all lobes
    value = bsdf.eval(ctx, si, mi.Vector3f(*toward_light))
    channels = [float(value[0]), float(value[1]), float(value[2])]
    assert channels[0] == channels[1] == channels[2], "material 'none' should be grey"
    return channels[0]


def bsdf_cases(kind, roughness):
    cases = []
    for ax, ay in roughness:
        bsdf = make_bsdf(kind, ax, ay)
        samples = []
        for tl, pl, tv, pv in PAIRS_DEG:
            wl, wv = direction(tl, pl), direction(tv, pv)
            value = bsdf_eval(bsdf, wv, wl)
            assert value == bsdf_eval(bsdf, wv, wl), "BSDF.eval is not deterministic"
            brdf = value / unit(wl)[2]
            # reciprocity: swapping the roles must give the same f_r
            swapped = bsdf_eval(bsdf, wl, wv) / unit(wv)[2]
            check(f"{kind} reciprocity α=({ax},{ay}) {wl} {wv}", swapped, brdf, 1e-5, floor=1e-30)
            expected = lobe(kind, wl, wv, f32(ax), f32(ay))
            rtol = 1e-5 if kind == "ggx" else 8e-3
            check(f"{kind} BRDF α=({ax},{ay}) L={wl} V={wv}", brdf, expected, rtol, floor=1e-18)
            samples.append({"wi": wl, "wo": wv, "eval": value, "brdf": brdf})
        case = {"samples": samples}
        if ax == ay:
            case.update({"alpha": ax, "alpha_float32": f32(ax)})
        else:
            case.update({"alpha_u": ax, "alpha_v": ay, "alpha_u_float32": f32(ax), "alpha_v_float32": f32(ay)})
        cases.append(case)
    return cases


def main():
    normals = [direction(t, p) for t, p in NORMALS_DEG]
    sample_visible = bool(mi.MicrofacetDistribution(mi.MicrofacetType.GGX, 0.3).sample_visible())
    bsdf_repr = str(make_bsdf("ggx", 0.3, 0.3))
    assert "sample_visible = 1" in bsdf_repr

    reference = {
        "provenance": {
            "generator": "Mitsuba 3",
            "mitsuba_version": mi.__version__,
            "variant": VARIANT,
            "precision": "float32 (scalar_rgb); inputs stored as the exact float32 values passed in",
            "command": COMMAND,
            "description": (
                "Reference values from Mitsuba 3's MicrofacetDistribution.eval (NDF D), "
                "MicrofacetDistribution.smith_g1 (G1) and the roughconductor BSDF's eval "
                "(material 'none', so Fresnel = 1). Independent of brdffit: the generator "
                "does not import it, and the tests do not import Mitsuba."
            ),
            "conventions": {
                "frame": "local shading frame: N = +z, alpha_u / alpha_x along +x, alpha_v / alpha_y along +y",
                "vectors": "float32 components of unit vectors; normalise in float64 before use",
                "wi": "towards the light (brdffit's L); passed to Mitsuba as BSDF.eval's wo argument",
                "wo": "towards the viewer (brdffit's V); passed to Mitsuba as si.wi (radiance mode)",
                "eval": "Mitsuba's BSDF.eval value: f_r * cos(theta of 'wi'), the light direction",
                "brdf": "eval / cos(theta of 'wi'): f_r in 1/sr",
                "beckmann_alpha": "Mitsuba's Beckmann alpha is the rms slope sigma",
                "g1": "smith_g1(v, m); m is the half vector of v and a fixed second direction, so v.m > 0",
                "zeros": "Mitsuba returns 0 where D * cos(theta_m) <= 1e-20 or float32 underflows",
            },
            "approximations": (
                "Mitsuba's Beckmann smith_g1 is a rational approximation (<0.35% relative error, "
                "1 for a >= 1.6); Beckmann G1 and Beckmann roughconductor entries carry "
                "approximate_g1 = true. Mitsuba's GGX smith_g1 is exact."
            ),
            "sample_visible_default": sample_visible,
            "sample_visible_note": "sample_visible changes sampling and pdf only, not eval",
        },
        "ndf": {
            "normals": normals,
            "normals_deg": [list(x) for x in NORMALS_DEG],
            "beckmann": [
                {"alpha": a, "alpha_float32": f32(a), "values": ndf_values("beckmann", a, a, normals)}
                for a in NDF_ALPHAS
            ],
            "ggx": [
                {"alpha": a, "alpha_float32": f32(a), "values": ndf_values("ggx", a, a, normals)} for a in NDF_ALPHAS
            ],
            "ggx_aniso": [
                {
                    "alpha_u": ax,
                    "alpha_v": ay,
                    "alpha_u_float32": f32(ax),
                    "alpha_v_float32": f32(ay),
                    "values": ndf_values("ggx", ax, ay, normals),
                }
                for ax, ay in NDF_ANISO
            ],
        },
        "smith_g1": {
            "ggx": {"approximate_g1": False, "cases": g1_cases("ggx")},
            "ggx_aniso": {"approximate_g1": False, "cases": g1_aniso_cases()},
            "beckmann": {"approximate_g1": True, "cases": g1_cases("beckmann")},
        },
        "roughconductor": {
            "ggx": {"approximate_g1": False, "cases": bsdf_cases("ggx", [(a, a) for a in BSDF_ALPHAS])},
            "ggx_aniso": {"approximate_g1": False, "cases": bsdf_cases("ggx", BSDF_ANISO)},
            "beckmann": {"approximate_g1": True, "cases": bsdf_cases("beckmann", [(a, a) for a in BSDF_ALPHAS])},
        },
    }
    text = json.dumps(reference, sort_keys=True, indent=1, ensure_ascii=True) + "\n"
    OUTPUT.write_text(text, encoding="utf-8")
    print(f"wrote {OUTPUT} ({len(text)} bytes)")


if __name__ == "__main__":
    main()
