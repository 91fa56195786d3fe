"""RGL ``.bsdf`` files: evaluated as Mitsuba 3's ``measured`` plugin evaluates the same file.

The files are written by ``data_synth.rgl`` from anisotropic GGX (a truth
to compare with); Mitsuba reads them with its own tensor reader and
``Marginal2D`` warps, so the comparison is with an independent
implementation.  Mitsuba works in float32: agreement to 1e-4 relative.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from brdffit import MeasurementFileError
from brdffit.cli import main
from brdffit.colour import spectra_to_linear_srgb
from brdffit.io import detect, read_measurements
from brdffit.io.rgl import read_rgl_table, read_tensor_file, write_tensor_file
from data_synth import rgl as synth_rgl

mi = pytest.importorskip("mitsuba")


def _directions(rng, n):
    theta = np.arccos(rng.uniform(0.05, 1.0, n))
    phi = rng.uniform(-np.pi, np.pi, n)
    return np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], axis=-1)


def _mitsuba(path, variant, wi, wo, wavelengths=None):
    mi.set_variant(variant)
    bsdf = mi.load_dict({"type": "measured", "filename": str(path)})
    out = []
    for a, b in zip(wi, wo):
        si = mi.SurfaceInteraction3f()
        si.wi = mi.Vector3f(*a)
        if wavelengths is not None:
            si.wavelengths = mi.Spectrum(*wavelengths)
        out.append(np.array(bsdf.eval(mi.BSDFContext(), si, mi.Vector3f(*b))))
    return np.array(out)


@pytest.mark.parametrize(
    "settings,variant",
    [
        (dict(alpha_x=0.3), "scalar_rgb"),
        (dict(alpha_x=0.2, alpha_y=0.5), "scalar_rgb"),
        (
            dict(alpha_x=0.3, wavelengths=np.linspace(360, 830, 12), reflectance=np.linspace(0.2, 0.9, 12)),
            "scalar_spectral",
        ),
    ],
    ids=["isotropic", "anisotropic", "spectral"],
)
def test_evaluation_matches_mitsubas_measured_plugin(tmp_path, rng, settings, variant):
    path = synth_rgl.write_ggx(tmp_path / "ggx.bsdf", **settings)
    assert detect(path).name == "rgl"
    table = read_rgl_table(path)
    wi, wo = _directions(rng, 150), _directions(rng, 150)
    ours = table.brdf_cos(wi, wo)
    if table.spectral:
        picked = [0, 3, 7, 11]  # Mitsuba evaluates four wavelengths at a time
        theirs = _mitsuba(path, variant, wi, wo, table.wavelengths[picked])
        ours = ours[:, picked]
    else:
        theirs = _mitsuba(path, variant, wi, wo)
    scale = np.maximum(np.abs(theirs).max(axis=1, keepdims=True), 1e-3)
    assert np.max(np.abs(ours - theirs) / scale) < 1e-4
    # and the file is the material it was written from, to its resolution
    alpha_y = settings.get("alpha_y", settings["alpha_x"])
    truth = synth_rgl.ggx_brdf(wi, wo, settings["alpha_x"], alpha_y, settings.get("reflectance", (0.9, 0.6, 0.3)))
    truth = truth * wo[:, 2:3]
    error = np.abs(table.brdf_cos(wi, wo) - truth).max(axis=1) / np.maximum(np.abs(truth).max(axis=1), 1e-3)
    assert np.median(error) < 0.05


def test_measurements_at_the_table_nodes_are_the_material(tmp_path):
    path = synth_rgl.write_ggx(tmp_path / "ggx.bsdf", alpha_x=0.3)
    m = read_measurements(path)
    assert m.channels == 3 and m.metadata["format"] == "rgl"
    assert len(np.unique(m.theta_i)) == 7 and np.all(m.theta_o <= 90.0)
    wi, wo = m.directions()
    truth = synth_rgl.ggx_brdf(wi, wo, 0.3, 0.3, (0.9, 0.6, 0.3))
    error = np.abs(m.values - truth).max(axis=1) / np.maximum(np.abs(truth).max(axis=1), 1e-3)
    assert np.median(error) < 2e-3 and np.percentile(error, 90) < 1e-2


def test_spectral_files_are_spectral_measurements_and_grey_when_flat(tmp_path):
    wavelengths = np.linspace(360, 830, 24)
    path = synth_rgl.write_ggx(tmp_path / "white.bsdf", alpha_x=0.3, wavelengths=wavelengths, reflectance=np.ones(24))
    m = read_measurements(path)
    assert m.spectral and m.channels == 24 and m.wavelengths == tuple(float(w) for w in wavelengths.astype(np.float32))
    np.testing.assert_allclose(
        m.values, np.repeat(m.values[:, :1], 24, axis=1), rtol=1e-6
    )  # flat: every wavelength alike
    rgb = m.to_rgb()
    # a spectrally flat material is grey: equal linear sRGB channels, each the spectrum's value
    assert rgb.channels == 3 and not rgb.spectral
    np.testing.assert_allclose(rgb.values[:, 1] / rgb.values[:, 0], 1.0, atol=3e-4)
    np.testing.assert_allclose(rgb.values[:, 2] / rgb.values[:, 0], 1.0, atol=3e-4)
    np.testing.assert_allclose(rgb.values[:, 1], m.values[:, 0], rtol=3e-4)


def test_linear_srgb_against_colour_sciences_own_integration():
    colour = pytest.importorskip("colour")
    wavelengths = np.linspace(360, 830, 48)
    np.testing.assert_allclose(spectra_to_linear_srgb(wavelengths, np.ones(48)), 1.0, atol=3e-4)  # white
    spectrum = 0.3 + 0.4 * np.sin(wavelengths / 50.0)
    distribution = colour.SpectralDistribution(dict(zip(wavelengths, spectrum)))
    distribution = distribution.copy().align(colour.SpectralShape(360, 830, 1))
    with warnings.catch_warnings():  # colour-science says it aligns D65 to the observer's 1 nm table
        warnings.simplefilter("ignore", colour.utilities.ColourRuntimeWarning)
        xyz = colour.sd_to_XYZ(distribution, illuminant=colour.SDS_ILLUMINANTS["D65"]) / 100.0
    expected = colour.XYZ_to_sRGB(xyz, apply_cctf_encoding=False)
    np.testing.assert_allclose(spectra_to_linear_srgb(wavelengths, spectrum), expected, atol=3e-3)
    with pytest.raises(ValueError, match="wavelengths must increase"):
        spectra_to_linear_srgb(wavelengths[::-1], spectrum)


def test_bad_tensor_files(tmp_path):
    good = synth_rgl.write_ggx(tmp_path / "good.bsdf", alpha_x=0.3)
    raw = good.read_bytes()
    cases = {
        "short.bsdf": (raw[:300], r"short\.bsdf:0: byte \d+: field .* runs past the end"),
        "version.bsdf": (raw[:12] + bytes([2, 0]) + raw[14:], r"version\.bsdf:0: byte 12: tensor file version 2\.0"),
        "magic.bsdf": (b"sensor" + raw[6:], r"magic\.bsdf:0: byte 0: not a tensor file"),
    }
    for name, (data, message) in cases.items():
        (tmp_path / name).write_bytes(data)
        with pytest.raises(MeasurementFileError, match=message):
            read_tensor_file(tmp_path / name)
    fields = dict(read_tensor_file(good))
    del fields["vndf"]
    write_tensor_file(tmp_path / "partial.bsdf", fields)
    with pytest.raises(MeasurementFileError, match=r"partial\.bsdf:0: not an RGL BSDF file: no vndf"):
        read_measurements(tmp_path / "partial.bsdf")


def test_synth_measures_a_table_file_on_any_design(tmp_path, capsys):
    path = synth_rgl.write_ggx(tmp_path / "ggx.bsdf", alpha_x=0.2, alpha_y=0.5)
    out = tmp_path / "m.csv"
    argv = ["synth", "--material", str(path), "--design", "random", "--n", "300", "--noise", "relative=0"]
    assert main([*argv, "--out", str(out), "--seed", "2"]) == 0
    assert "(rgl table)" in capsys.readouterr().out
    m = read_measurements(out)
    wi, wo = m.directions()
    expected = read_rgl_table(path).lookup(wi, wo)
    np.testing.assert_allclose(m.values, expected, rtol=1e-12)
    with pytest.raises(SystemExit, match="2"):  # RGL is read only
        main(["convert", str(path), str(tmp_path / "m.bsdf"), "--to", "rgl"])
    assert "invalid choice: 'rgl'" in capsys.readouterr().err
