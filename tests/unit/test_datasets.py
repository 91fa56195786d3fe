"""brdffit.datasets: the NBRDF evaluator, the MERL .binary format, the published tables and their conversions."""

import json
import struct
from pathlib import Path

import numpy as np
import pytest

import brdffit
from brdffit.datasets import merl, nbrdf, published

DATA = Path(__file__).parent.parent / "data"
ARCHIVES = Path(__file__).resolve().parents[3] / "shared" / "data" / "nbrdf"


def random_pairs(rng, n, lower=0.0):
    """Random direction pairs over the whole sphere (some below the horizon) when lower < 0."""

    def draw():
        z = rng.uniform(lower, 1.0, n)
        phi = rng.uniform(0, 2 * np.pi, n)
        s = np.sqrt(1 - z * z)
        return np.stack([s * np.cos(phi), s * np.sin(phi), z], axis=-1)

    return draw(), draw()


# -- NBRDF --------------------------------------------------------------------------


def test_collections_and_names():
    assert len(nbrdf.names("merl")) == 100 and len(nbrdf.names("rgl")) == 51 and len(nbrdf.names("nielsen")) == 8
    assert "merl/blue-acrylic" in nbrdf.names()
    assert nbrdf.load("blue-acrylic").name == "merl/blue-acrylic"
    with pytest.raises(ValueError, match="unknown material 'blue-acrylc'.*did you mean.*blue-acrylic"):
        nbrdf.load("blue-acrylc")
    with pytest.raises(ValueError, match="unknown collection"):
        nbrdf.load("mitsuba/blue-acrylic")


def test_reference_values():
    """Values from tools/regen_nbrdf.py: h5 weights, the original repository's Rodrigues rotations."""
    reference = json.loads((DATA / "nbrdf_reference.json").read_text())
    assert len(reference["points"]) >= 10
    for point in reference["points"]:
        value = nbrdf.load(point["material"]).evaluate(
            point["theta_i"], point["phi_i"], point["theta_o"], point["phi_o"]
        )[0]
        np.testing.assert_allclose(value, point["rgb"], rtol=1e-12, atol=1e-300, err_msg=point["material"])


def test_zero_below_the_horizon_and_finite_above(rng):
    wi, wo = random_pairs(rng, 20_000, lower=-1.0)
    for name in ("merl/blue-acrylic", "merl/pink-plastic", "rgl/" + nbrdf.names("rgl")[0].split("/")[1]):
        f = nbrdf.load(name).brdf(wi, wo)
        below = (wi[:, 2] <= 0) | (wo[:, 2] <= 0)
        assert below.sum() > 10_000 and np.all(f[below] == 0.0)
        assert np.all(np.isfinite(f)) and np.all(f >= 0.0) and np.all(f[~below].max(axis=0) > 0)


def test_network_input_is_the_rusinkiewicz_frame(rng):
    """h = (sin θh, 0, cos θh) and d = ωi in the half-vector frame: brdffit.geometry agrees."""
    wi, wo = random_pairs(rng, 500, lower=0.05)
    x, valid = nbrdf.network_input(wi, wo)
    theta_h, _, theta_d, phi_d = (np.asarray(a) for a in brdffit.geometry.directions_to_rusinkiewicz(wi, wo))
    assert np.all(valid)
    np.testing.assert_allclose(x[:, :3], np.stack([np.sin(theta_h), 0 * theta_h, np.cos(theta_h)], -1), atol=1e-12)
    d = np.stack([np.sin(theta_d) * np.cos(phi_d), np.sin(theta_d) * np.sin(phi_d), np.cos(theta_d)], -1)
    np.testing.assert_allclose(x[:, 3:], d, atol=1e-12)


def test_isotropy():
    """Rotating both directions about N leaves an NBRDF unchanged (it sees only θh, d)."""
    m = nbrdf.load("merl/gold-metallic-paint")
    a = m.evaluate([30, 50], [0, 10], [35, 20], [170, 250])
    b = m.evaluate([30, 50], [77, 87], [35, 20], [247, 327])
    np.testing.assert_allclose(a, b, rtol=1e-12)


@pytest.mark.skipif(not ARCHIVES.is_dir(), reason="the NBRDF archives (../shared/data/nbrdf) are not in this checkout")
def test_shipped_npz_matches_the_archives():
    """The shipped weights are the .h5 weights bit for bit (regenerate: python tools/regen_nbrdf.py)."""
    pytest.importorskip("h5py")
    import importlib.util

    spec = importlib.util.spec_from_file_location("regen_nbrdf", Path(__file__).parents[2] / "tools" / "regen_nbrdf.py")
    regen = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(regen)
    for collection, filename in regen.ARCHIVES.items():
        materials = regen.read_archive(ARCHIVES / filename)
        assert sorted(materials) == [n.split("/", 1)[1] for n in nbrdf.names(collection)]
        for name in list(materials)[::17]:
            shipped = nbrdf.load(f"{collection}/{name}").weights
            for key, value in materials[name].items():
                assert np.array_equal(shipped[key], value.astype(np.float64)), (collection, name, key)


def test_measure_is_a_virtual_gonioreflectometer():
    import data_synth

    design = data_synth.make_design("in_plane", theta_i=[20, 40], step=5.0, theta_max=80.0)
    clean = nbrdf.measure("merl/blue-acrylic", design.theta_i, design.phi_i, design.theta_o, design.phi_o)
    noisy = nbrdf.synthesize_material("merl/blue-acrylic", design, data_synth.Noise(relative=0.02), seed=3)
    again = nbrdf.synthesize_material("merl/blue-acrylic", design, data_synth.Noise(relative=0.02), seed=3)
    assert clean.channels == 3 and clean.stderr is None and noisy.stderr is not None
    np.testing.assert_array_equal(noisy.values, again.values)
    ratio = noisy.values / clean.values
    assert 0.01 < np.std(np.log(ratio)) < 0.03
    assert noisy.metadata["material"] == "merl/blue-acrylic" and noisy.metadata["noise"] == {"relative": 0.02}


# -- MERL .binary -------------------------------------------------------------------


@pytest.fixture(scope="module")
def merl_file(tmp_path_factory):
    material = nbrdf.load("merl/gold-metallic-paint")
    table = merl.tabulate(material.brdf, material.name)
    path = merl.write_merl(table, tmp_path_factory.mktemp("merl") / "gold-metallic-paint.binary")
    return material, table, path


def test_merl_round_trip(merl_file, rng):
    material, table, path = merl_file
    assert path.stat().st_size == merl.FILE_SIZE == 12 + 3 * 90 * 90 * 180 * 8
    assert struct.unpack("<3i", path.read_bytes()[:12]) == (90, 90, 180)
    back = merl.read_merl(path)
    np.testing.assert_array_equal(np.isnan(back.rgb), np.isnan(table.rgb))
    ok = ~np.isnan(table.rgb)
    np.testing.assert_allclose(back.rgb[ok], table.rgb[ok], rtol=1e-15, atol=0)
    # cells below the horizon are missing, as in MERL's files (negative values)
    assert 0.2 < back.missing / merl.CELLS < 0.3
    # lookups at random directions return the NBRDF at the centre of the cell BRDFRead.cpp picks
    wi, wo = random_pairs(rng, 3000, lower=0.05)
    i, j, k = merl.cell_index(*merl.half_diff_angles(wi, wo))
    centres = [c[i, j, k] for c in merl.cell_centres()]
    expected = material.brdf(*merl.directions_from_half_diff(*centres))
    got = back.lookup(wi, wo)
    fine = np.all(np.isfinite(got), axis=1)
    assert fine.mean() > 0.95
    np.testing.assert_allclose(got[fine], expected[fine], rtol=1e-12)
    # and to Measurements: every sample equals the NBRDF at its own direction pair
    m = merl.to_measurements(back, stride=(3, 9, 18))
    np.testing.assert_allclose(m.values, material.evaluate(m.theta_i, m.phi_i, m.theta_o, m.phi_o), rtol=1e-9)


def test_merl_indexing_follows_brdfread():
    half = np.pi / 2
    i, j, k = merl.cell_index(
        np.array([0.0, -1e-9, half, 0.5 * half, 1e-4]),
        np.array([0.0, half, 2.0, 0.3, 0.0]),
        np.array([0.0, -0.1, np.pi, -np.pi + 1e-9, 3.0]),
    )
    assert list(i) == [0, 0, 89, int(np.sqrt(0.5 * 8100)), int(np.sqrt(1e-4 / half * 8100))]
    assert list(j) == [0, 89, 89, int(0.3 / half * 90), 0]
    # φd < 0 folds by +π (reciprocity); φd = π clamps to 179
    assert list(k) == [0, int((np.pi - 0.1) / np.pi * 180), 179, 0, int(3.0 / np.pi * 180)]


@pytest.mark.parametrize(
    "cut,match",
    [
        (lambda raw: raw[:-8], "truncated: 34,992,004 bytes"),
        (lambda raw: raw[:6], "shorter than its 12-byte header"),
        (lambda raw: raw + b"\0" * 8, "too long"),
        (lambda raw: struct.pack("<3i", 90, 90, 360) + raw[12:], r"header dimensions \(90, 90, 360\)"),
    ],
)
def test_merl_rejects_bad_files(merl_file, tmp_path, cut, match):
    bad = tmp_path / "bad.binary"
    bad.write_bytes(cut(merl_file[2].read_bytes()))
    with pytest.raises(ValueError, match=match) as error:
        merl.read_merl(bad)
    assert str(bad) in str(error.value)


def test_merl_writer_refuses_bad_tables(tmp_path):
    with pytest.raises(ValueError, match=r"\(90, 90, 180, 3\)"):
        merl.write_merl(np.zeros((90, 90, 90, 3)), tmp_path / "x.binary")
    table = np.zeros(merl.DIMS + (3,))
    table[0, 0, 0, 0] = -1.0
    with pytest.raises(ValueError, match="negative"):
        merl.write_merl(table, tmp_path / "x.binary")


# -- published tables -------------------------------------------------------------


@pytest.mark.parametrize("table", published.TABLES)
def test_every_line_of_every_table_parses(table):
    fits = published.read_table(table)
    path = Path(published.__file__).parent / "data" / "published_fits" / f"{table}.fit"
    lines = [line for line in path.read_text().splitlines() if line.strip() and not line.startswith("#")]
    assert len(fits) == len(lines) == (86 if table.startswith("ngan") else 100)
    assert len({f.material for f in fits}) == len(fits)
    merl_names = {n.split("/", 1)[1] for n in nbrdf.names("merl")}
    assert {f.material for f in fits} <= merl_names
    for f in fits:
        assert len(f.diffuse) == 3 and all(v >= 0 for v in f.diffuse) and f.params


@pytest.mark.parametrize("table", published.CSV_TABLES)
def test_csv_tables_parse(table):
    rows = published.read_csv_table(table)
    assert len(rows) == 100 and all(isinstance(r["name"], str) for r in rows)
    assert all(isinstance(v, float) for r in rows for k, v in r.items() if k not in ("name", "otherName"))


def test_parser_reports_bad_lines():
    good = "x = Aggregate(Lambertian(albedo = [0.1, 0.2, 0.3]), NganWard(albedo = [1, 2, 3], roughness = 0.1))"
    fit = published.parse_line(good)
    assert fit.params == {"albedo": [1.0, 2.0, 3.0], "roughness": 0.1} and fit.diffuse == (0.1, 0.2, 0.3)
    for bad, match in [
        (good[:-1], "expected"),
        (good.replace("Lambertian", "Diffuse"), "Lambertian"),
        (good.replace("[0.1, 0.2, 0.3]", "[0.1, 0.2]"), r"\[r, g, b\]"),
        (good + " extra", "unexpected"),
        (good.replace("0.1,", "0.1;"), "cannot read"),
    ]:
        with pytest.raises(published.TableError, match=match):
            published.parse_line(bad, "t.fit", 7)


EXACT = ["ngan_cooktorrance", "ngan_ward", "ngan_blinnphong"]


def _angles(wi, wo):
    return [
        np.rad2deg(np.arccos(wi[:, 2])),
        np.rad2deg(np.arctan2(wi[:, 1], wi[:, 0])),
        np.rad2deg(np.arccos(wo[:, 2])),
        np.rad2deg(np.arctan2(wo[:, 1], wo[:, 0])),
    ]


@pytest.mark.parametrize("table", EXACT)
def test_exact_conversions_reproduce_the_published_model(table, rng):
    """brdffit's model with the converted parameters equals the published one as bbm defines it, on every
    material, to rounding (relative to 1e-9 of the peak in the far tails, where exp(−tan²θh/α²) underflows)."""
    wi, wo = random_pairs(rng, 400, lower=0.02)
    worst = 0.0
    for fit in published.read_table(table):
        name, params, exact = published.to_brdffit(fit)
        assert exact
        ours = np.asarray(brdffit.evaluate(brdffit.models.get(name, channels=3), params, *_angles(wi, wo)))
        theirs = published.evaluate(fit, wi, wo)
        worst = max(worst, float(np.max(np.abs(ours - theirs) / np.maximum(theirs, 1e-9 * theirs.max()))))
    assert worst < 1e-9, worst


@pytest.mark.parametrize("table", ["low_cooktorrance_E1", "low_cooktorrance_E2"])
def test_low_cook_torrance_conversion_is_exact_at_normal_fresnel(table, rng):
    """Löw's Cook–Torrance uses Cook's Fresnel with an index η; brdffit's Schlick with f0 = ((η−1)/(η+1))²
    agrees where V·H → 1 (here: mirror pairs with θi ≤ 10°, < 1 %), and differs towards grazing angles."""
    theta = rng.uniform(0.5, 10.0, 50)
    phi = rng.uniform(0, 360, 50)
    angles = [theta, phi, theta, phi + 180.0]
    wi, wo = brdffit.geometry.directions_from_degrees(*angles)
    skipped = 0
    for fit in published.read_table(table):
        try:
            name, params, exact = published.to_brdffit(fit)
        except ValueError as error:  # white-fabric2 (E1): σ = 2.09 is beyond brdffit's Beckmann range
            assert "outside brdffit's range" in str(error)
            skipped += 1
            continue
        assert not exact
        ours = np.asarray(brdffit.evaluate(brdffit.models.get(name, channels=3), params, *angles))
        theirs = published.evaluate(fit, wi, wo)
        np.testing.assert_allclose(ours, theirs, rtol=0.01, err_msg=fit.material)
    assert skipped <= 1


def lobe_albedo(fn, theta_i_deg=30.0, n_rho=400, n_psi=96):
    """∫ fn(ωi, ωo) cos θo dωo over a 25° cone about the mirror direction (graded in the cone angle)."""
    ti = np.deg2rad(theta_i_deg)
    wi = np.array([np.sin(ti), 0.0, np.cos(ti)])
    mirror, e1, e2 = np.array([-wi[0], 0.0, wi[2]]), np.array([np.cos(ti), 0.0, np.sin(ti)]), np.array([0.0, 1, 0])
    u = (np.arange(n_rho) + 0.5) / n_rho
    rho, drho = np.deg2rad(25.0) * u**3, np.deg2rad(25.0) * 3 * u**2 / n_rho
    psi = 2 * np.pi * (np.arange(n_psi) + 0.5) / n_psi
    r, s = np.meshgrid(rho, psi, indexing="ij")
    wo = (
        np.cos(r)[..., None] * mirror + np.sin(r)[..., None] * (np.cos(s)[..., None] * e1 + np.sin(s)[..., None] * e2)
    ).reshape(-1, 3)
    weight = (np.sin(r) * drho[:, None] * 2 * np.pi / n_psi).ravel() * np.clip(wo[:, 2], 0, None)
    return np.sum(fn(np.broadcast_to(wi, wo.shape), wo) * weight[:, None], axis=0)


@pytest.mark.parametrize(
    "material", ["blue-acrylic", "black-obsidian", "silicon-nitrade", "alum-bronze", "delrin", "gold-metallic-paint2"]
)
def test_published_highlights_match_the_nbrdf(material):
    """The highlight energy (lobe albedo at θi = 30°, diffuse removed) of every converted table is within
    a factor of 3.5 of the material's NBRDF; NganBlinnPhong only when read as a half-vector lobe.

    Measured: Cook–Torrance 0.36–0.80, Ward 0.59–1.31, Blinn–Phong (N·H)^n 0.43–1.11, and bbm's
    literal mirror reading (R·V)^n 0.12–0.37, about 3.5× less than the half-vector reading.
    """
    m = nbrdf.load("merl/" + material)
    for table in EXACT:
        fit = published.fits_by_material(table)[material]
        kd = np.asarray(fit.diffuse) / np.pi
        reference = lobe_albedo(lambda a, b, kd=kd: m.brdf(a, b) - kd)[1]
        ratio = lobe_albedo(lambda a, b, fit=fit, kd=kd: published.evaluate(fit, a, b) - kd)[1] / reference
        assert 1 / 3.5 < ratio < 3.5, (table, ratio)
        if table == "ngan_blinnphong":
            mirror = (
                lobe_albedo(lambda a, b, fit=fit, kd=kd: published.evaluate(fit, a, b, blinn_phong="mirror") - kd)[1]
                / reference
            )
            assert mirror < 0.4 and ratio / mirror > 2.5, (ratio, mirror)
