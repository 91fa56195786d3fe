"""``brdffit export`` as a user runs it: synth → fit → export, the printed report, and every bad input."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from brdffit.cli import main
from tests.cli_run import run

from ..unit.test_export import validate_gltf, write_maps


def one_line_error(err):
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert "Traceback" not in err
    return lines[0]


@pytest.fixture(scope="module")
def fit_json(tmp_path_factory):
    """A GGX fit of synthetic hemisphere data, through the CLI."""
    folder = tmp_path_factory.mktemp("fit")
    assert (
        main(
            [
                "synth",
                "--model",
                "ggx",
                "--param",
                "alpha=0.3",
                "--param",
                "kd=0.2",
                "--param",
                "ks=0.5",
                "--design",
                "hemisphere",
                "--theta-i",
                "0,30,60",
                "--step",
                "10",
                "--phi-step",
                "30",
                "--noise",
                "relative=0.01",
                "--out",
                str(folder / "d.csv"),
                "--quiet",
            ]
        )
        == 0
    )
    assert (
        main(["fit", str(folder / "d.csv"), "--model", "ggx", "--json", str(folder / "fit.json"), "--multistart", "2"])
        == 0
    )
    return folder / "fit.json"


def test_synth_fit_export_all_targets(fit_json, tmp_path, capsys):
    capsys.readouterr()
    fit = json.loads(fit_json.read_text())
    code, out, err = run(
        capsys, "export", str(fit_json), "--to", "mitsuba", "--out", str(tmp_path / "m.xml"), "--verify"
    )
    assert code == 0, err
    assert "mitsuba: ggx fit (exact)" in out and "expected error vs the fit" in out
    assert "Mitsuba 3 evaluation vs the fit" in out and f"wrote {tmp_path / 'm.xml'}" in out
    xml = (tmp_path / "m.xml").read_text()
    assert '<bsdf type="blendbsdf"' in xml and "mitsuba_verification" in xml
    alpha = fit["params"]["alpha"]["value"]
    assert f'value="{alpha:.9g}"' in xml  # α copied

    code, out, err = run(capsys, "export", str(fit_json), "--to", "gltf", "--out", str(tmp_path / "m.gltf"))
    assert code == 0, err
    document = json.loads((tmp_path / "m.gltf").read_text())
    validate_gltf(document)
    extras = document["materials"][0]["extras"]["brdffit"]
    assert extras["fit"]["params"]["alpha"] == alpha and extras["exact"] is True
    assert "KHR_materials_specular" in out and "note:" in out
    # the fit's physical validity travels with the material (a GGX lobe with ks < 1: albedo below 1)
    assert extras["validity"]["albedo"]["exceeds_one"] is False and 0 < extras["validity"]["albedo"]["max"] < 1
    assert "physical validity of the fit: max directional albedo" in out

    code, out, err = run(
        capsys,
        "export",
        str(fit_json),
        "--to",
        "materialx",
        "--out",
        str(tmp_path / "m.mtlx"),
        "--name",
        "painted metal",
    )
    assert code == 0, err
    text = (tmp_path / "m.mtlx").read_text()
    assert '<surfacematerial name="painted_metal"' in text and "refitted" in out
    assert "energy compensation" in out

    # an existing output is never replaced without --force
    code, _, err = run(capsys, "export", str(fit_json), "--to", "gltf", "--out", str(tmp_path / "m.gltf"))
    assert code == 2 and "file exists" in one_line_error(err)
    code, out, _ = run(
        capsys, "export", str(fit_json), "--to", "gltf", "--out", str(tmp_path / "m.gltf"), "--force", "--quiet"
    )
    assert code == 0 and out == ""


def _fit_file(tmp_path, data, name="fit.json"):
    path = tmp_path / name
    path.write_text(json.dumps(data))
    return path


GGX = {
    "model": "ggx",
    "channels": 1,
    "options": {},
    "params": {"kd": {"value": 0.2}, "ks": {"value": 0.5}, "alpha": {"value": 0.3}},
}


@pytest.mark.parametrize(
    "argv,expected",
    [
        (["--to", "blender", "--out", "x.xml"], "invalid choice: 'blender'"),
        (["--to", "gltf", "--out", "x.xml"], "a gltf export is .gltf"),
        (["--to", "mitsuba", "--out", "x.mtlx"], "a mitsuba export is .xml or .json"),
        (["--to", "gltf", "--out", "x.gltf", "--verify"], "--verify applies to --to mitsuba only"),
        (["--to", "gltf", "--out", "missing/x.gltf"], "does not exist"),
    ],
)
def test_bad_arguments(tmp_path, capsys, monkeypatch, argv, expected):
    monkeypatch.chdir(tmp_path)
    path = _fit_file(tmp_path, GGX)
    code, _, err = run(capsys, "export", str(path), *argv)
    assert code == 2 and expected in one_line_error(err)


@pytest.mark.parametrize(
    "data,to,expected",
    [
        (
            {**GGX, "params": {"kd": {"value": 0.2}, "ks": {"value": 0.5}}},
            "mitsuba",
            "the ggx fit is missing parameter(s) alpha",
        ),
        ({"hello": 1}, "gltf", 'no "model" name'),
        ({**GGX, "model": "ggx+phong_x"}, "gltf", "unknown model"),
        (
            {
                "model": "beckmann+ggx",
                "params": {"kd": 0.1, "ks": 0.5, "sigma_0": 0.1, "alpha_1": 0.3, "w_0": 0.5, "w_1": 0.5},
            },
            "gltf",
            "no export path to gltf for the mixture",
        ),
        (
            {"model": "heidrich_seidel", "options": {"thread_phi": 30}, "params": {"kd": 0.1, "ks": 0.5, "s": 20}},
            "mitsuba",
            "no export path to mitsuba for heidrich_seidel",
        ),
        (
            {
                "model": "ggx",
                "channels": 3,
                "params": {"kd_r": 0.6, "kd_g": 0.5, "kd_b": 0.5, "ks_r": 0.7, "ks_g": 0.5, "ks_b": 0.5, "alpha": 0.3},
            },
            "mitsuba",
            "RGB reflectances",
        ),
    ],
)
def test_bad_fit_files_exit_2(tmp_path, capsys, data, to, expected):
    path = _fit_file(tmp_path, data)
    suffix = {"mitsuba": ".xml", "gltf": ".gltf", "materialx": ".mtlx"}[to]
    code, _, err = run(capsys, "export", str(path), "--to", to, "--out", str(tmp_path / f"out{suffix}"))
    assert code == 2 and expected in one_line_error(err)
    assert not (tmp_path / f"out{suffix}").exists()


def test_unreadable_inputs(tmp_path, capsys):
    (tmp_path / "bad.json").write_text("{not json")
    code, _, err = run(capsys, "export", str(tmp_path / "bad.json"), "--to", "gltf", "--out", str(tmp_path / "o.gltf"))
    assert code == 2 and "not valid JSON" in one_line_error(err)
    code, _, err = run(capsys, "export", str(tmp_path / "none.json"), "--to", "gltf", "--out", str(tmp_path / "o.gltf"))
    assert code == 2 and "no such file" in one_line_error(err)
    code, _, err = run(capsys, "export", str(tmp_path), "--to", "gltf", "--out", str(tmp_path / "o"))
    assert code == 2 and "no maps.json" in one_line_error(err)


def test_maps_folder_to_gltf_texture_set(tmp_path, capsys):
    write_maps(tmp_path / "maps")
    code, out, err = run(capsys, "export", str(tmp_path / "maps"), "--to", "mitsuba", "--out", str(tmp_path / "x"))
    assert code == 2 and "to --to gltf only" in one_line_error(err)
    code, out, err = run(capsys, "export", str(tmp_path / "maps"), "--to", "gltf", "--out", str(tmp_path / "set.gltf"))
    assert code == 0, err
    assert "6 of 6 texels refitted" in out and "expected error vs the fit" in out and "95th percentile" in out
    validate_gltf(json.loads((tmp_path / "set.gltf").read_text()))
    for name in ("set_baseColor.png", "set_metallicRoughness.png", "set_refit_error.exr"):
        assert (tmp_path / name).stat().st_size > 0
    code, _, err = run(capsys, "export", str(tmp_path / "maps"), "--to", "gltf", "--out", str(tmp_path / "set.gltf"))
    assert code == 2 and "file exists" in one_line_error(err)
    assert not any(p.name.startswith(".set") for p in Path(tmp_path).iterdir())  # no staging left behind
