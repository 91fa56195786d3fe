"""Spectral measurements: N wavelength channels read, written, fitted and converted to sRGB.

Checked against what is known independently: the truth of a synthetic spectral
file (its per-band albedos and roughness, recovered by the fit), the identity
of write → read, the linearity of the sRGB conversion (a flat spectrum is grey;
σ_rgb from Monte-Carlo draws), and the exactness of a spectral fit's RGB export
(the RGB material evaluated equals the spectral one seen in sRGB).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import brdffit
import brdffit.export
from brdffit import MeasurementFileError, Measurements
from brdffit.cli import main
from brdffit.colour import linear_srgb_matrix
from brdffit.io import read_measurements, write_measurements

WAVELENGTHS = (450.0, 500.0, 550.0, 600.0, 650.0)
KD = dict(zip(WAVELENGTHS, (0.05, 0.10, 0.20, 0.35, 0.50)))
KS = dict(zip(WAVELENGTHS, (0.60, 0.55, 0.50, 0.45, 0.40)))
ALPHA = 0.25


def _truth():
    params = {"alpha": ALPHA}
    for w in WAVELENGTHS:
        params[f"kd_{w:g}nm"] = KD[w]
        params[f"ks_{w:g}nm"] = KS[w]
    return brdffit.models.get("ggx", wavelengths=WAVELENGTHS), params


def _design(rng, n):
    theta_i = rng.uniform(0, 75, n)
    theta_o = rng.uniform(0, 80, n)
    phi_o = rng.uniform(0, 360, n)
    # a third of the samples near the mirror direction, where the lobe is
    near = rng.random(n) < 0.35
    theta_o[near] = np.clip(theta_i[near] + rng.normal(0, 8, near.sum()), 0, 85)
    phi_o[near] = 180.0 + rng.normal(0, 8, near.sum())
    return theta_i, np.zeros(n), theta_o, np.mod(phi_o, 360.0)


def _spectral(rng, n=1500, relative=0.02):
    model, params = _truth()
    angles = _design(rng, n)
    f = brdffit.evaluate(model, params, *angles)
    stderr = relative * f + 1e-4
    return Measurements(*angles, f + stderr * rng.standard_normal(f.shape), stderr, wavelengths=WAVELENGTHS)


def test_a_spectral_csv_round_trips_and_names_its_channels(tmp_path, rng):
    m = _spectral(rng, n=40)
    m = Measurements(
        *(getattr(m, a) for a in ("theta_i", "phi_i", "theta_o", "phi_o")),
        m.values,
        m.stderr,
        rng.uniform(0, 2, len(m)),
        wavelengths=(450.0, 500.0, 552.5, 600.0, 650.0),
    )
    assert m.channel_names == ("450nm", "500nm", "552p5nm", "600nm", "650nm")
    assert m.kind == "spectral (5 wavelengths, 450–650 nm)"
    path = write_measurements(m, tmp_path / "s.csv")
    header = path.read_text().splitlines()[0]
    assert header == "theta_i,phi_i,theta_o,phi_o,wavelength,value,stderr,weight"
    back = read_measurements(path)
    assert back.wavelengths == m.wavelengths
    for name in ("theta_i", "phi_i", "theta_o", "phi_o", "values", "stderr", "weight"):
        np.testing.assert_array_equal(getattr(back, name), getattr(m, name))
    # ASTM E1392 keeps the spectrum as one column per wavelength
    astm = write_measurements(m, tmp_path / "s.astm")
    assert "VARS theta_i,phi_i,theta_s,phi_s,450nm,500nm,552.5nm,600nm,650nm" in astm.read_text()
    again = read_measurements(astm)
    assert again.wavelengths == m.wavelengths
    np.testing.assert_array_equal(again.values, m.values)
    # rows in any order, with comments between them: the same measurements
    lines = path.read_text().splitlines()
    shuffled = [lines[0]] + [lines[k] for k in rng.permutation(np.arange(1, len(lines)))]
    shuffled.insert(3, "# a comment")
    (tmp_path / "shuffled.csv").write_text("\n".join(shuffled) + "\n")
    other = read_measurements(tmp_path / "shuffled.csv")
    order = np.lexsort((other.theta_o, other.theta_i))
    np.testing.assert_array_equal(other.values[order], m.values[np.lexsort((m.theta_o, m.theta_i))])


@pytest.mark.parametrize(
    "rows,message",
    [
        ("30,0,30,180,450,1\n30,0,30,180,550,1\n10,0,10,180,450,1\n", r"s\.csv:4: this geometry has no row at 550 nm"),
        ("30,0,30,180,450,1\n30,0,30,180,550,1\n30,0,30,180,450,2\n", r"s\.csv:4:5: a second row at 450 nm .* line 2"),
        ("30,0,30,180,450,1\n30,0,30,180,-550,1\n", r"s\.csv:3:5: wavelength = -550 nm must be > 0"),
    ],
)
def test_a_bad_spectral_csv_names_the_line(tmp_path, rows, message):
    path = tmp_path / "s.csv"
    path.write_text("theta_i,phi_i,theta_o,phi_o,wavelength,value\n" + rows)
    with pytest.raises(MeasurementFileError, match=message):
        read_measurements(path)


def test_a_bad_spectral_csv_header_or_weight(tmp_path):
    path = tmp_path / "s.csv"
    path.write_text("theta_i,phi_i,theta_o,phi_o,wavelength,r,g,b\n30,0,30,180,450,1,1,1\n")
    with pytest.raises(MeasurementFileError, match=r"s\.csv:1:5: a 'wavelength' column goes with 'value'"):
        read_measurements(path)
    path.write_text("theta_i,phi_i,theta_o,phi_o,wavelength,value,weight\n30,0,30,180,450,1,1\n30,0,30,180,550,1,2\n")
    with pytest.raises(MeasurementFileError, match=r"s\.csv:3:7: weight 2 differs"):
        read_measurements(path)
    # one wavelength is mono data, the wavelength kept
    path.write_text("theta_i,phi_i,theta_o,phi_o,wavelength,value\n30,0,30,180,550,1\n20,0,20,180,550,2\n")
    m = read_measurements(path)
    assert m.channels == 1 and not m.spectral and m.metadata["wavelength_nm"] == 550.0


def test_linear_srgb_of_spectral_measurements(rng):
    n = 200
    angles = (rng.uniform(0, 80, n), np.zeros(n), rng.uniform(0, 80, n), np.full(n, 180.0))
    wavelengths = np.linspace(380, 780, 41)
    flat = Measurements(*angles, np.outer(rng.uniform(0.1, 2, n), np.ones(41)), wavelengths=wavelengths)
    rgb = flat.to_rgb()
    np.testing.assert_allclose(rgb.values, flat.values[:, :3], rtol=5e-4)  # a flat spectrum is grey, of its value
    # σ_rgb from the linear map against the spread of converted noisy spectra
    values = 0.2 + 0.1 * np.sin(wavelengths / 40.0) * np.ones((n, 1))
    stderr = np.full((n, 41), 0.01)
    noisy = Measurements(*angles, values, stderr, wavelengths=wavelengths)
    draws = (values[0] + stderr[0] * rng.standard_normal((20000, 41))) @ linear_srgb_matrix(wavelengths)
    np.testing.assert_allclose(noisy.to_rgb().stderr[0], draws.std(axis=0), rtol=0.03)
    assert rgb.to_rgb() is rgb  # RGB (and mono) data stay as they are


def test_a_spectral_file_is_fitted_per_band_and_exported_as_its_srgb_image(tmp_path, rng, capsys):
    """One lobe shape, one kd and ks per wavelength, each within 2 % of the truth; the RGB export is exact."""
    path = write_measurements(_spectral(rng), tmp_path / "spectral.csv")
    fit_json = tmp_path / "fit.json"
    assert main(["fit", str(path), "--model", "ggx", "--json", str(fit_json)]) == 0
    out = capsys.readouterr().out
    assert "1500 samples × 5 channel(s)" in out and "kd_650nm" in out
    data = json.loads(fit_json.read_text())
    assert data["wavelengths"] == list(WAVELENGTHS)
    fitted = {name: entry["value"] for name, entry in data["params"].items()}
    assert fitted["alpha"] == pytest.approx(ALPHA, rel=0.02)
    for w in WAVELENGTHS:
        assert fitted[f"kd_{w:g}nm"] == pytest.approx(KD[w], rel=0.02)
        assert fitted[f"ks_{w:g}nm"] == pytest.approx(KS[w], rel=0.02)
    # the export's material: kd and ks in sRGB, the lobe as fitted; evaluated, the spectral fit seen in sRGB
    material = brdffit.export.load(fit_json)
    assert material.model.channels == 3 and material.params["alpha"] == fitted["alpha"]
    model = brdffit.models.get("ggx", wavelengths=WAVELENGTHS)
    angles = _design(rng, 50)
    spectral = brdffit.evaluate(model, fitted, *angles) @ linear_srgb_matrix(WAVELENGTHS)
    np.testing.assert_allclose(brdffit.evaluate(material.model, material.params, *angles), spectral, rtol=1e-10)
    assert all(material.stderr[f"{s}_{c}"] > 0 for s in ("kd", "ks") for c in "rgb")
    # a model of other channels is refused, naming both
    with pytest.raises(ValueError, match=r"model has 3 channel\(s\) \(r, g, b\), the data 5 \(450nm"):
        brdffit.fit(read_measurements(path), brdffit.models.get("ggx", channels=3))


def test_spectral_data_from_the_command_line(tmp_path, rng, capsys):
    path = write_measurements(_spectral(rng, n=30), tmp_path / "spectral.csv")
    assert main(["show", str(path), "--no-plot"]) == 0
    out = capsys.readouterr().out
    assert "spectral (5 wavelengths, 450–650 nm)" in out and "550nm" in out
    assert main(["show", str(path), "--no-plot", "--to-rgb"]) == 0
    assert "30  (RGB;" in capsys.readouterr().out
    assert main(["convert", str(path), str(tmp_path / "rgb.csv"), "--to-rgb"]) == 0
    assert read_measurements(tmp_path / "rgb.csv").channels == 3
    # Zemax holds Monochrome or XYZ: a spectrum must be converted first, and the message says how
    assert main(["convert", str(path), str(tmp_path / "s.bsdf"), "--to", "zemax"]) == 2
    assert "--to-rgb" in capsys.readouterr().err
    # a batch takes mono or RGB and says what to do with spectra
    with pytest.raises(ValueError, match=r"batched fits take mono or RGB data, not spectral .*Measurements.to_rgb\(\)"):
        brdffit.fit_batch([read_measurements(path)], "ggx")
