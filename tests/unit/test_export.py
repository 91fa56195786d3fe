"""Exports to Mitsuba 3, glTF 2.0 and MaterialX: round trips through the renderers' own definitions.

* Mitsuba: the exported XML is loaded and evaluated by Mitsuba 3 itself
  (``scalar_rgb``, a test dependency) at measurement directions.  Its
  ``eval`` is f_r · cos θ of the light direction, so it is divided by cos θi.
  Beckmann and GGX exports must agree with the fitted model within 1 % over
  the lobe: Mitsuba's Beckmann G1 is Walter's rational approximation (≤ 0.35 %
  per G1, two of them), GGX differs by float32 rounding only (≤ 1e-5 here).
  Refitted exports must agree with their *reported* residual.
* glTF: outputs validate against the glTF 2.0 JSON schemas shipped in
  ``tests/data/gltf`` (source and licence in its README); the BRDF used to
  refit is checked against an independent transcription of the
  specification's appendix B and KHR_materials_specular.
* MaterialX: the document's BSDF network is parsed back and evaluated with
  an independent implementation of the nodes; with MaterialX installed it is
  also validated against the MaterialX node definitions.
"""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import jax.numpy as jnp
import numpy as np
import pytest

import brdffit
from brdffit.export import gltf, materialx, mitsuba, plan
from brdffit.export import maps as maps_module
from brdffit.export import refit as rf
from brdffit.export.common import from_dict

DATA = Path(__file__).resolve().parent.parent / "data"
SCHEMAS = DATA / "gltf"


def material(model, params, channels=1, options=None, name="material"):
    """A FittedMaterial from values, as a fit JSON would hold them."""
    data = {
        "model": model,
        "channels": channels,
        "options": options or {},
        "params": {k: {"value": v, "stderr": 0.01} for k, v in params.items()},
        "statistics": {"converged": True},
    }
    return from_dict(data, name)


# -- glTF schema validation -----------------------------------------------------------------


def _registry():
    from referencing import Registry, Resource
    from referencing.jsonschema import DRAFT4

    return Registry().with_resources(
        (p.name, Resource.from_contents(json.loads(p.read_text(encoding="utf-8")), default_specification=DRAFT4))
        for p in SCHEMAS.glob("*.schema.json")
    )


# The root rules glTF.schema.json states for the properties brdffit writes
ROOT = {
    "type": "object",
    "required": ["asset"],
    "properties": {
        "asset": {"$ref": "asset.schema.json"},
        "materials": {"type": "array", "items": {"$ref": "material.schema.json"}, "minItems": 1},
        "textures": {"type": "array", "items": {"$ref": "texture.schema.json"}, "minItems": 1},
        "images": {"type": "array", "items": {"$ref": "image.schema.json"}, "minItems": 1},
        "samplers": {"type": "array", "items": {"$ref": "sampler.schema.json"}, "minItems": 1},
        "extensionsUsed": {"type": "array", "items": {"type": "string"}, "uniqueItems": True, "minItems": 1},
        "extensions": {"$ref": "extension.schema.json"},
        "extras": {"$ref": "extras.schema.json"},
    },
    "additionalProperties": False,
}
EXTENSION_SCHEMAS = {
    "KHR_materials_specular": "material.KHR_materials_specular.schema.json",
    "KHR_materials_anisotropy": "material.KHR_materials_anisotropy.schema.json",
}


def validate_gltf(document: dict) -> None:
    """Validate a glTF document against the shipped schemas; AssertionError listing every violation."""
    from jsonschema import Draft4Validator

    registry = _registry()
    errors = [
        f"{'/'.join(map(str, e.absolute_path))}: {e.message}"
        for e in Draft4Validator(ROOT, registry=registry).iter_errors(document)
    ]
    used = set(document.get("extensionsUsed", []))
    for k, mat in enumerate(document.get("materials", [])):
        for name, ext in (mat.get("extensions") or {}).items():
            if name not in used:
                errors.append(f"materials/{k}: extension {name} not in extensionsUsed")
            if name in EXTENSION_SCHEMAS:
                schema = json.loads((SCHEMAS / EXTENSION_SCHEMAS[name]).read_text(encoding="utf-8"))
                errors += [
                    f"materials/{k}/extensions/{name}: {e.message}"
                    for e in Draft4Validator(schema, registry=registry).iter_errors(ext)
                ]
        pbr = mat.get("pbrMetallicRoughness", {})
        for key in ("baseColorTexture", "metallicRoughnessTexture"):
            if key in pbr and not pbr[key].get("index", 0) < len(document.get("textures", [])):
                errors.append(f"materials/{k}: {key} index out of range")
    for k, texture in enumerate(document.get("textures", [])):
        if texture.get("source", 0) >= len(document.get("images", [])):
            errors.append(f"textures/{k}: source out of range")
    assert not errors, "\n".join(errors)


def test_validator_rejects_invalid_documents():
    """The validator is not vacuous: it catches what the schemas forbid."""
    validate_gltf({"asset": {"version": "2.0"}, "materials": [{"pbrMetallicRoughness": {"metallicFactor": 0.5}}]})
    bad = [
        {"materials": []},  # no asset
        {"asset": {"version": "2"}},  # version pattern
        {"asset": {"version": "2.0"}, "materials": [{"pbrMetallicRoughness": {"roughnessFactor": 1.5}}]},
        {"asset": {"version": "2.0"}, "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1]}}]},
        {"asset": {"version": "2.0"}, "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {}}}]},
        {"asset": {"version": "2.0"}, "materials": [{"extensions": {"KHR_materials_specular": {}}}]},
        {
            "asset": {"version": "2.0"},
            "extensionsUsed": ["KHR_materials_specular"],
            "materials": [{"extensions": {"KHR_materials_specular": {"specularFactor": 2.0}}}],
        },
        {
            "asset": {"version": "2.0"},
            "extensionsUsed": ["KHR_materials_anisotropy"],
            "materials": [{"extensions": {"KHR_materials_anisotropy": {"anisotropyStrength": -0.1}}}],
        },
        {"asset": {"version": "2.0"}, "images": [{"name": "no uri"}]},
    ]
    for document in bad:
        with pytest.raises(AssertionError):
            validate_gltf(document)


# -- an independent glTF appendix B -----------------------------------------------------------


def _gltf_reference(
    wi,
    wo,
    base_color,
    metallic,
    roughness,
    specular=None,
    specular_color=None,
    anisotropy=None,
    rotation=0.0,
    correlated=False,
):
    """glTF 2.0 appendix B ('complete model', separable V) with KHR_materials_specular / anisotropy, in numpy.

    Transcribed from the specification and the extensions' README
    (fresnel_mix with f0_color and weight; αt = mix(α, 1, s²)); ``wi`` = L, ``wo`` = V.
    """
    c = np.atleast_1d(np.asarray(base_color, float))
    h = wi + wo
    h /= np.linalg.norm(h, axis=-1, keepdims=True)
    nl, nv, nh, vh = wi[:, 2], wo[:, 2], h[:, 2], np.sum(wo * h, axis=-1)
    alpha = roughness**2
    if anisotropy is None:
        d = alpha**2 / (np.pi * (nh**2 * (alpha**2 - 1) + 1) ** 2)
        if correlated:
            v = 0.5 / (
                nl * np.sqrt(nv**2 * (1 - alpha**2) + alpha**2) + nv * np.sqrt(nl**2 * (1 - alpha**2) + alpha**2)
            )
        else:
            v = 1.0 / (
                (nl + np.sqrt(alpha**2 + (1 - alpha**2) * nl**2)) * (nv + np.sqrt(alpha**2 + (1 - alpha**2) * nv**2))
            )
    else:
        at, ab = alpha + anisotropy**2 * (1 - alpha), alpha
        t = np.array([math.cos(rotation), math.sin(rotation), 0.0])
        b = np.array([-math.sin(rotation), math.cos(rotation), 0.0])
        th, bh = h @ t, h @ b
        a2 = at * ab
        f = np.stack([ab * th, at * bh, a2 * nh], axis=-1)
        w2 = a2 / np.sum(f * f, axis=-1)
        d = a2 * w2 * w2 / np.pi
        gv = nl * np.linalg.norm(np.stack([at * (wo @ t), ab * (wo @ b), nv], -1), axis=-1)
        gl = nv * np.linalg.norm(np.stack([at * (wi @ t), ab * (wi @ b), nl], -1), axis=-1)
        v = 0.5 / (gv + gl)
    spec = (v * d)[:, None]
    s5 = ((1 - np.abs(vh)) ** 5)[:, None]
    metal = spec * (c + (1 - c) * s5)
    if specular is None:
        fr = 0.04 + 0.96 * s5
        dielectric = (1 - fr) * c / np.pi + fr * spec
    else:
        f0 = np.minimum(0.04 * np.atleast_1d(specular_color), 1.0)
        fr = f0 + (1 - f0) * s5
        dielectric = (1 - specular * np.max(fr, axis=-1, keepdims=True)) * c / np.pi + specular * fr * spec
    return (1 - metallic) * dielectric + metallic * metal


def _random_pairs(n, seed=3, theta_max=80.0):
    rng = np.random.default_rng(seed)
    cos_min = math.cos(math.radians(theta_max))

    def draw():
        t = np.arccos(rng.uniform(cos_min, 1.0, n))
        p = rng.uniform(0, 2 * np.pi, n)
        return np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], -1)

    return draw(), draw()


@pytest.mark.parametrize(
    "case",
    [
        {"base_color": [0.6], "metallic": 0.3, "roughness": 0.5},
        {
            "base_color": [0.8, 0.4, 0.2],
            "metallic": 0.0,
            "roughness": 0.3,
            "specular": 0.7,
            "specular_color": [10.0, 30.0, 2.0],
        },
        {"base_color": [0.5], "metallic": 0.6, "roughness": 0.4, "anisotropy": 0.7, "rotation": 0.4},
        {"base_color": [0.6], "metallic": 0.3, "roughness": 0.5, "correlated": True},
    ],
)
def test_gltf_model_is_appendix_b(case):
    wi, wo = _random_pairs(400)
    channels = len(case["base_color"])
    target = gltf.GltfModel(
        channels=channels,
        specular="specular" in case,
        anisotropic="anisotropy" in case,
        rotation=case.get("rotation", 0.0),
        masking="correlated" if case.get("correlated") else gltf.APPENDIX_B,
    )
    values = dict(zip(target.channel_names("base_color"), case["base_color"]))
    values.update(metallic=case["metallic"], roughness=case["roughness"])
    if "specular" in case:
        values["specular"] = case["specular"]
        values.update(zip(target.channel_names("specular_color"), case["specular_color"]))
    if "anisotropy" in case:
        values["anisotropy"] = case["anisotropy"]
    got = rf.target_values(
        target, values, rf.Directions(wi, wo, np.ones(len(wi)), np.zeros(len(wi), int), np.ones(len(wi)))
    )
    np.testing.assert_allclose(got, _gltf_reference(wi, wo, **case), rtol=1e-10)


def test_gltf_exact_for_ggx_through_khr_materials_specular():
    """specularColor 25 ⇒ f0 = 1, F ≡ specular: kd/π + ks·S_GGX is reproduced exactly (checked with appendix B)."""
    mat = material("ggx", {"kd": 0.2, "ks": 0.45, "alpha": 0.3}, channels=1)
    result = gltf.plan(mat)
    assert result.exact and result.refit is None
    assert result.metrics["rel_rms"] < 1e-12 and result.metrics["max_rel_lobe"] < 1e-12
    document = gltf.document(result)
    validate_gltf(document)
    m = document["materials"][0]
    spec = m["extensions"]["KHR_materials_specular"]
    assert spec["specularColorFactor"] == [25.0] * 3 and math.isclose(spec["specularFactor"], 0.45)
    pbr = m["pbrMetallicRoughness"]
    assert pbr["metallicFactor"] == 0.0 and math.isclose(pbr["roughnessFactor"], math.sqrt(0.3))
    wi, wo = _random_pairs(300)
    reference = _gltf_reference(
        wi,
        wo,
        pbr["baseColorFactor"][0],
        0.0,
        pbr["roughnessFactor"],
        spec["specularFactor"],
        spec["specularColorFactor"],
    )[:, 0]
    theta_i, phi_i = np.degrees(np.arccos(wi[:, 2])), np.degrees(np.arctan2(wi[:, 1], wi[:, 0]))
    theta_o, phi_o = np.degrees(np.arccos(wo[:, 2])), np.degrees(np.arctan2(wo[:, 1], wo[:, 0]))
    fitted = brdffit.evaluate("ggx", mat.params, theta_i, phi_i, theta_o, phi_o)
    np.testing.assert_allclose(reference, fitted, rtol=1e-10)
    # metadata: the conversions and the expected error are in the material's extras
    extras = m["extras"]["brdffit"]
    assert extras["exact"] is True and extras["expected_error"]["rel_rms"] < 1e-12
    assert any("specularColorFactor" in c["parameter"] for c in extras["conversions"])


def test_gltf_refit_recovers_a_representable_material():
    """A GGX fit with kd = 0, ks = 1 is glTF's metal with baseColor 1: the core refit must find it."""
    result = gltf.plan(material("ggx", {"kd": 0.0, "ks": 1.0, "alpha": 0.25}), extensions="none")
    assert not result.exact and result.refit is not None
    values = result.extra["renderer_values"]
    assert values["metallic"] > 0.999 and values["base_color"] > 0.999
    assert math.isclose(values["roughness"], 0.5, rel_tol=1e-4)
    assert result.metrics["rel_rms"] < 1e-3
    validate_gltf(gltf.document(result))


def test_gltf_refit_reports_a_real_residual():
    """Beckmann is not GGX and has no Fresnel: the refit's reported error is measured, not zero."""
    mat = material("beckmann", {"kd": 0.1, "ks": 0.6, "sigma": 0.25})
    result = gltf.plan(mat, extensions="none")
    assert 0.02 < result.metrics["rel_rms"] < 0.5
    # the reported number is the error of the written values, recomputed here at the same directions
    dirs = rf.directions([(0.25, 0.25)])
    values = result.extra["renderer_values"]
    again = rf.compare(result.extra["_target"], values, mat.model, mat.params, dirs)
    assert math.isclose(again["rel_rms"], result.metrics["rel_rms"], rel_tol=1e-9)
    document = gltf.document(result)
    validate_gltf(document)
    assert document["materials"][0]["extras"]["brdffit"]["refit"]["status"]
    assert "KHR_materials_specular" not in json.dumps(document["materials"][0].get("extensions", {}))


def test_gltf_anisotropy_extension_json_validates():
    target = gltf.GltfModel(channels=3, specular=True, anisotropic=True, rotation=math.pi / 2)
    values = {
        "base_color_r": 0.5,
        "base_color_g": 0.4,
        "base_color_b": 0.3,
        "metallic": 0.2,
        "roughness": 0.4,
        "specular": 0.8,
        "specular_color_r": 25.0,
        "specular_color_g": 20.0,
        "specular_color_b": 1.0,
        "anisotropy": 0.6,
    }
    mat, used = gltf.material_json(target, values, "m", {"generator": "test"})
    assert used == ["KHR_materials_anisotropy", "KHR_materials_specular"]
    assert mat["extensions"]["KHR_materials_anisotropy"] == {
        "anisotropyStrength": 0.6,
        "anisotropyRotation": math.pi / 2,
    }
    validate_gltf({"asset": {"version": "2.0"}, "extensionsUsed": used, "materials": [mat]})


def test_gltf_has_no_path_for_mixtures():
    mat = material("beckmann+beckmann", {"kd": 0.1, "ks": 0.5, "sigma_0": 0.1, "sigma_1": 0.4, "w_0": 0.5, "w_1": 0.5})
    with pytest.raises(ValueError, match="no export path to gltf.*one\\s+specular lobe"):
        gltf.plan(mat)


# -- Mitsuba -----------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def mi():
    module = pytest.importorskip("mitsuba", reason="Mitsuba 3 is a test dependency: pip install -e '.[test]'")
    if module.variant() is None:
        module.set_variant("scalar_rgb")
    return module


def _measurement_directions(anisotropic=False):
    """A gonioreflectometer design: data_synth's hemisphere grid (θi 0…75°), with φi rotated if anisotropic."""
    import data_synth

    design = data_synth.make_design("hemisphere", theta_i=[0, 20, 40, 60, 75], theta_step=5.0, phi_step=15.0)
    phi_i = design.phi_i if not anisotropic else np.resize([0.0, 30.0, 60.0, 90.0], len(design))
    return rf.Directions.from_degrees(design.theta_i, phi_i, design.theta_o, design.phi_o + phi_i)


def _mitsuba_brdf(mi, bsdf, dirs):
    """Mitsuba's eval(ctx, si, wo=light) / cos θ(light), with si.wi the viewer: f_r, (N, 3)."""
    si = mi.SurfaceInteraction3f()
    si.sh_frame = mi.Frame3f(mi.Vector3f(0.0, 0.0, 1.0))
    ctx = mi.BSDFContext()
    out = []
    for light, viewer in zip(dirs.wi, dirs.wo):
        si.wi = mi.Vector3f(*map(float, viewer))
        value = bsdf.eval(ctx, si, mi.Vector3f(*map(float, light)))
        out.append([float(value[0]), float(value[1]), float(value[2])])
    return np.asarray(out) / dirs.wi[:, 2:3]


def _lobe_relative_error(f_mitsuba, material_, dirs):
    f, specular = rf.source_values(material_.model, material_.params, dirs)
    lobe = specular >= 0.01 * specular.max(axis=0)
    return float(np.max(np.abs(f_mitsuba[:, : f.shape[1]] - f)[lobe] / f[lobe]))


EXACT_MITSUBA = [
    ("beckmann", {"kd": 0.2, "ks": 0.6, "sigma": 0.15}, 1, 1e-2),
    ("ggx", {"kd": 0.1, "ks": 0.5, "alpha": 0.3}, 1, 1e-5),
    ("ggx_aniso", {"kd": 0.1, "ks": 0.5, "alpha_x": 0.08, "alpha_y": 0.35}, 1, 1e-5),
    (
        "beckmann+ggx",
        {
            "kd_r": 0.1,
            "kd_g": 0.2,
            "kd_b": 0.05,
            "ks_r": 0.5,
            "ks_g": 0.4,
            "ks_b": 0.6,
            "sigma_0": 0.05,
            "alpha_1": 0.4,
            "w_0": 0.3,
            "w_1": 0.7,
        },
        3,
        1e-2,
    ),
]


@pytest.mark.parametrize("model,params,channels,tolerance", EXACT_MITSUBA, ids=[c[0] for c in EXACT_MITSUBA])
def test_mitsuba_round_trip_exact(mi, tmp_path, model, params, channels, tolerance):
    mat = material(model, params, channels)
    result = mitsuba.plan(mat)
    assert result.exact and result.metrics["max_rel_lobe"] < 1e-12
    path = mitsuba.write(result, tmp_path / "bsdf.xml")
    bsdf = mi.load_file(str(path))
    dirs = _measurement_directions(anisotropic=model == "ggx_aniso")
    assert _lobe_relative_error(_mitsuba_brdf(mi, bsdf, dirs), mat, dirs) <= tolerance
    text = path.read_text(encoding="utf-8")
    assert "brdffit export metadata" in text and '"exact": true' in text


def test_mitsuba_beckmann_difference_is_the_g1_approximation(mi):
    """The ≤ 1 % of Beckmann is Mitsuba's G1, not the export: it is not zero, and GGX's is 1e-6."""
    dirs = _measurement_directions()
    mat = material("beckmann", {"kd": 0.0, "ks": 1.0, "sigma": 0.3})
    error = _lobe_relative_error(_mitsuba_brdf(mi, mi.load_dict(mitsuba.plan(mat).document), dirs), mat, dirs)
    assert 1e-3 < error < 1e-2


def test_mitsuba_refit_matches_its_reported_residual(mi, tmp_path):
    """A height-correlated GGX fit is refitted with Mitsuba's separable G; Mitsuba's own error is the reported one."""
    mat = material("ggx", {"kd": 0.15, "ks": 0.6, "alpha": 0.35}, options={"masking": "correlated"})
    result = mitsuba.plan(mat)
    assert not result.exact and result.refit["status"]
    reported = result.metrics
    assert 1e-3 < reported["rel_rms"] < 0.1
    path = mitsuba.write(result, tmp_path / "bsdf.json")
    bsdf = mi.load_dict(json.loads(path.read_text(encoding="utf-8"))["bsdf"])
    measured = mitsuba.verify(result)
    assert math.isclose(measured["rel_rms"], reported["rel_rms"], rel_tol=1e-3)
    assert math.isclose(measured["max_rel_lobe"], reported["max_rel_lobe"], rel_tol=1e-3)
    # and Mitsuba's evaluation through our own loop agrees with verify's
    dirs = rf.directions([(0.35, 0.35)])
    f, specular = rf.source_values(mat.model, mat.params, dirs)
    ours = rf.residual_metrics(_mitsuba_brdf(mi, bsdf, dirs)[:, :1], f, specular, dirs)
    assert math.isclose(ours["rel_rms"], reported["rel_rms"], rel_tol=1e-3)


def test_blend_tree_reproduces_the_sum():
    """Nested blendbsdf weights multiply to A_j / Σ A, and each reflectance is A_j / weight_j."""
    terms = [({"type": "diffuse"}, "reflectance", [0.2]), ({"type": "a"}, "r", [0.3]), ({"type": "b"}, "r", [0.1])]
    tree, total = mitsuba.blend_tree(terms)
    assert math.isclose(total, 0.6)

    def effective(node, scale=1.0):
        if node["type"] != "blendbsdf":
            return [(node["type"], scale * next(v for k, v in node.items() if k in ("reflectance", "r")))]
        w = node["weight"]
        return effective(node["bsdf_0"], scale * (1 - w)) + effective(node["bsdf_1"], scale * w)

    got = dict(effective(tree))
    assert got == pytest.approx({"diffuse": 0.2, "a": 0.3, "b": 0.1}, rel=1e-14)


def test_mitsuba_rgb_reflectance_above_one_has_no_path():
    mat = material(
        "ggx", {"kd_r": 0.6, "kd_g": 0.5, "kd_b": 0.5, "ks_r": 0.7, "ks_g": 0.5, "ks_b": 0.5, "alpha": 0.3}, channels=3
    )
    with pytest.raises(ValueError, match="no export path to mitsuba.*RGB reflectances"):
        mitsuba.plan(mat)
    mono = mitsuba.plan(material("ggx", {"kd": 0.6, "ks": 0.7, "alpha": 0.3}))
    assert any("not energy conserving" in n for n in mono.notes)


def test_mitsuba_has_no_path_for_a_rotated_thread():
    mat = material("heidrich_seidel", {"kd": 0.1, "ks": 0.5, "s": 20.0}, options={"thread_phi": 30})
    with pytest.raises(ValueError, match="no export path to mitsuba for heidrich_seidel"):
        mitsuba.plan(mat)


# -- MaterialX ---------------------------------------------------------------------------------


def _mtlx_reference(document: str, wi, wo):
    """Evaluate the exported MaterialX network independently: Lambert + GGX (height-correlated G at √(αx αy))."""
    root = ET.fromstring(document)
    nodes = {n.get("name"): n for n in root}

    def inputs(node):
        return {i.get("name"): i.get("value") or i.get("nodename") for i in node.findall("input")}

    def vec(text):
        return np.array([float(v) for v in text.split(",")])

    def evaluate(name):
        node = nodes[name]
        args = inputs(node)
        if node.tag == "add":
            return evaluate(args["in1"]) + evaluate(args["in2"])
        if node.tag == "oren_nayar_diffuse_bsdf":
            assert float(args["roughness"]) == 0.0
            return np.broadcast_to(vec(args["color"]) / np.pi, (len(wi), 3))
        assert node.tag == "generalized_schlick_bsdf" and args["distribution"] == "ggx"
        assert vec(args["color82"]).tolist() == [1, 1, 1] and float(args["exponent"]) == 5
        ax, ay = vec(args["roughness"])
        h = wi + wo
        h /= np.linalg.norm(h, axis=-1, keepdims=True)
        d = 1.0 / (np.pi * ax * ay * ((h[:, 0] / ax) ** 2 + (h[:, 1] / ay) ** 2 + h[:, 2] ** 2) ** 2)
        a2 = ax * ay
        nl, nv = wi[:, 2], wo[:, 2]
        g = 2 * nl * nv / (nv * np.sqrt(a2 + (1 - a2) * nl**2) + nl * np.sqrt(a2 + (1 - a2) * nv**2))
        c0, c90 = vec(args["color0"]), vec(args["color90"])
        s5 = ((1 - np.sum(wo * h, axis=-1)) ** 5)[:, None]
        return (c0 + (c90 - c0) * s5) * (d * g / (4 * nl * nv))[:, None]

    material_node = root.find("surfacematerial")
    surface = nodes[inputs(material_node)["surfaceshader"]]
    return evaluate(inputs(surface)["bsdf"])


def test_materialx_exact_for_correlated_ggx():
    mat = material(
        "ggx",
        {"kd_r": 0.3, "kd_g": 0.2, "kd_b": 0.1, "ks_r": 0.6, "ks_g": 0.5, "ks_b": 0.4, "alpha": 0.25},
        channels=3,
        options={"masking": "correlated"},
    )
    result = materialx.plan(mat)
    assert result.exact and result.metrics["rel_rms"] < 1e-12
    text = materialx.to_mtlx(result)
    wi, wo = _random_pairs(300)
    dirs = rf.Directions(wi, wo, np.ones(len(wi)), np.zeros(len(wi), int), np.ones(len(wi)))
    f, _ = rf.source_values(mat.model, mat.params, dirs)
    np.testing.assert_allclose(_mtlx_reference(text, wi, wo), f, rtol=1e-7)  # 9 significant digits written
    root = ET.fromstring(text)
    assert "expected error" in root.get("doc") and root.find("surfacematerial").get("doc")
    assert max(result.extra["energy_compensation"]) > 1.0


def test_materialx_refit_of_separable_ggx_is_measured_and_valid(tmp_path):
    mat = material("ggx", {"kd": 0.2, "ks": 0.5, "alpha": 0.3})
    result = materialx.plan(mat)
    assert not result.exact and 1e-3 < result.metrics["rel_rms"] < 0.1
    path = materialx.write(result, tmp_path / "m.mtlx")
    text = path.read_text(encoding="utf-8")
    wi, wo = _random_pairs(200)
    values = result.extra["renderer_values"]
    dirs = rf.Directions(wi, wo, np.ones(len(wi)), np.zeros(len(wi), int), np.ones(len(wi)))
    expected = rf.target_values(result.extra["_target"], values, dirs)
    np.testing.assert_allclose(_mtlx_reference(text, wi, wo)[:, :1], expected, rtol=1e-7)


def test_materialx_document_validates_against_the_node_definitions(tmp_path):
    mx = pytest.importorskip("MaterialX", reason="optional: pip install materialx to validate against its library")
    mat = material(
        "ggx+ggx",
        {
            "kd_r": 0.1,
            "kd_g": 0.2,
            "kd_b": 0.3,
            "ks_r": 0.5,
            "ks_g": 0.4,
            "ks_b": 0.3,
            "alpha_0": 0.1,
            "alpha_1": 0.3,
            "w_0": 0.4,
            "w_1": 0.6,
        },
        channels=3,
        options={"masking": "correlated"},
    )  # exact: two lobes, three added BSDFs
    path = materialx.write(materialx.plan(mat), tmp_path / "m.mtlx")
    doc = mx.createDocument()
    mx.readFromXmlFile(doc, str(path))
    library = mx.createDocument()
    mx.loadLibraries(mx.getDefaultDataLibraryFolders(), mx.getDefaultDataSearchPath(), library)
    doc.importLibrary(library)
    valid, message = doc.validate()
    assert valid, message


# -- fit JSON reading ----------------------------------------------------------------------------


@pytest.mark.parametrize(
    "data,match",
    [
        ({"params": {}}, 'no "model"'),
        ({"model": "phong_plus", "params": {}}, "unknown model"),
        ({"model": "ggx", "params": {"kd": {"value": 0.1}, "ks": {"value": 0.5}}}, "missing parameter.*alpha"),
        ({"model": "ggx", "params": {"kd": 0.1, "ks": 0.5, "alpha": "wide"}}, "alpha is not a finite number"),
        ({"model": "ggx", "params": {"kd": 0.1, "ks": 0.5, "alpha": 7.0}}, "alpha"),
        ({"model": "ggx", "channels": 2, "params": {}}, "channels"),
        ({"ranking": [], "fits": {}}, "no successful fit"),
    ],
)
def test_bad_fit_json(data, match):
    with pytest.raises(ValueError, match=match):
        from_dict(data, "fit.json")


def test_fit_result_and_comparison_json_are_read():
    comparison = {
        "ranking": [{"model": "ggx"}],
        "fits": {
            "ggx": {"model": "ggx", "params": {"kd": {"value": 0.1}, "ks": {"value": 0.5}, "alpha": {"value": 0.2}}},
            "beckmann": {"model": "beckmann", "params": {"kd": 0.1, "ks": 0.5, "sigma": 0.2}},
        },
    }
    assert from_dict(comparison).model.name == "ggx"
    assert from_dict(comparison, model="beckmann").params["sigma"] == 0.2
    with pytest.raises(ValueError, match="no fit of 'ward'"):
        from_dict(comparison, model="ward")
    with pytest.raises(ValueError, match="unknown export target"):
        plan(comparison, "blender")


# -- SVBRDF maps → glTF texture set ------------------------------------------------------------------


def write_maps(folder: Path, width=3, height=2, seed=1):
    """A maps folder as the SVBRDF fit writes it: maps.json + params.exr (OpenImageIO, float32)."""
    import OpenImageIO as oiio

    folder.mkdir()
    rng = np.random.default_rng(seed)
    kd = rng.uniform(0.05, 0.4, (height, width))
    ks = rng.uniform(0.2, 0.6, (height, width))
    alpha = rng.uniform(0.1, 0.5, (height, width))
    status = np.zeros((height, width))
    status[0, 0] = 3
    names = ["kd", "ks", "alpha", "kd.stderr", "ks.stderr", "alpha.stderr", "status"]
    data = np.stack([kd, ks, alpha, 0.01 * kd, 0.01 * ks, 0.01 * alpha, status], axis=-1).astype(np.float32)
    spec = oiio.ImageSpec(width, height, len(names), oiio.FLOAT)
    spec.channelnames = tuple(names)
    out = oiio.ImageOutput.create(str(folder / "params.exr"))
    assert out.open(str(folder / "params.exr"), spec) and out.write_image(data)
    out.close()
    (folder / "maps.json").write_text(
        json.dumps(
            {
                "model": "ggx",
                "channels": 1,
                "options": {},
                "width": width,
                "height": height,
                "parameters": ["kd", "ks", "alpha"],
            }
        )
    )
    return {"kd": kd, "ks": ks, "alpha": alpha}


def _read(path):
    import OpenImageIO as oiio

    image = oiio.ImageInput.open(str(path))
    pixels = image.read_image(oiio.FLOAT)
    image.close()
    return np.asarray(pixels, float)


def test_maps_export_to_gltf_texture_set(tmp_path):
    truth = write_maps(tmp_path / "maps")
    maps = maps_module.read_maps(tmp_path / "maps")
    assert maps.model.name == "ggx" and maps.status[0, 0] == 3
    np.testing.assert_allclose(maps.values["alpha"], truth["alpha"], rtol=1e-7)
    summary = maps_module.export_maps(maps, tmp_path / "out")
    out = tmp_path / "out"
    assert {p.name for p in out.iterdir()} == {"material.gltf", *maps_module.FILES}
    document = json.loads((out / "material.gltf").read_text(encoding="utf-8"))
    validate_gltf(document)
    assert summary["texels"] == 6 and summary["texels_fit_not_converged"] == 1
    # roughness in G, metallic in B: the 8-bit PNG holds the float maps to half a step
    png = _read(out / "metallicRoughness.png")
    exr = _read(out / "metallicRoughness.exr")
    assert png.shape == (2, 3, 3)
    np.testing.assert_allclose(png[..., 1:], exr[..., 1:], atol=0.5 / 255 + 1e-6)
    base_png = _read(out / "baseColor.png")
    base_exr = _read(out / "baseColor.exr")
    np.testing.assert_allclose(maps_module.srgb_decode(base_png), base_exr, atol=0.02)
    np.testing.assert_allclose(maps_module.srgb_encode(base_exr), base_png, atol=0.5 / 255 + 1e-6)
    # each texel's stored values are a refit of that texel: check one against a single refit, and its error
    error = _read(out / "refit_error.exr")[..., 0]
    texel = material(
        "ggx",
        {
            "kd": float(maps.values["kd"][1, 2]),
            "ks": float(maps.values["ks"][1, 2]),
            "alpha": float(maps.values["alpha"][1, 2]),
        },
    )
    rough = exr[1, 2, 1]
    metal = exr[1, 2, 2]
    color = base_exr[1, 2, 0]
    dirs = rf.directions([(truth["alpha"].min(),) * 2, (truth["alpha"].max(),) * 2], **maps_module.TEXEL_DIRECTIONS)
    target = gltf.GltfModel(channels=1)
    again = rf.compare(
        target, {"base_color": color, "metallic": metal, "roughness": rough}, texel.model, texel.params, dirs
    )
    assert math.isclose(again["rel_rms"], error[1, 2], rel_tol=1e-3, abs_tol=1e-5)
    single = rf.refit(
        target,
        texel.model,
        texel.params,
        dirs,
        [{"base_color": 0.3, "metallic": m, "roughness": 0.5} for m in (0.02, 0.5, 0.98)],
    )
    assert single.metrics["rel_rms"] >= error[1, 2] - 0.01  # the batch found as good a minimum
    extras = document["materials"][0]["extras"]["brdffit"]
    assert extras["expected_error"]["rel_rms_max"] == pytest.approx(float(error.max()), rel=1e-6)
    assert document["images"][1]["uri"] == "metallicRoughness.png"


def test_maps_bad_input(tmp_path):
    with pytest.raises(ValueError, match="no maps.json"):
        maps_module.read_maps(tmp_path)
    write_maps(tmp_path / "maps")
    meta = json.loads((tmp_path / "maps" / "maps.json").read_text())
    meta["model"] = "beckmann"  # the EXR has alpha, not sigma
    (tmp_path / "maps" / "maps.json").write_text(json.dumps(meta))
    with pytest.raises(ValueError, match="no channel for parameter.*sigma"):
        maps_module.read_maps(tmp_path / "maps")


def test_refit_directions_integrate_the_cosine_weighted_hemisphere():
    """The quadrature of refit.directions: ∫∫ cos θi cos θo dωi dωo over θ ≤ 85° = (π sin²85°)².

    The θo = 85° cut is a kink in half-vector coordinates, which Gauss–Legendre
    resolves slowly: measured 0.21 % for the total and ≤ 1 % per incidence for a
    Lambertian albedo (sin²85°), hence 3e-3 and 1.5e-2.
    """
    for anisotropic in (False, True):
        dirs = rf.directions([(0.05, 0.05), (0.5, 0.5)], anisotropic)
        exact = (math.pi * math.sin(math.radians(85.0)) ** 2) ** 2
        assert math.isclose(dirs.weight.sum(), exact, rel_tol=3e-3)
        # a Lambertian's directional albedo is 1 at every incidence
        theta, albedo = rf.quadrature_albedo(np.full((len(dirs), 1), 1.0 / np.pi) * dirs.used[:, None], dirs)
        np.testing.assert_allclose(albedo[:, 0], math.sin(math.radians(85.0)) ** 2, rtol=1.5e-2)
        assert len(theta) == 8
    assert len(rf.directions([(0.1, 0.1)])) == len(rf.directions([(0.5, 0.5)])) == 3072
    assert jnp.asarray(dirs.wo).shape == (12288, 3)
