"""The command line as a user runs it: outputs, messages and exit codes."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

import brdffit
from brdffit.cli import main
from tests.cli_run import run

DATA = Path(__file__).parent.parent / "data"


def _one_line_error(err):
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert "Traceback" not in err
    return lines[0]


def test_synth_then_show(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, _ = run(
        capsys,
        "synth",
        "--model",
        "ggx",
        "--param",
        "alpha=0.3",
        "--noise",
        "relative=0.02",
        "--seed",
        "5",
        "--out",
        "d.csv",
    )
    assert code == 0 and "wrote d.csv" in out and "alpha=0.3" in out
    m = brdffit.read_csv("d.csv")
    assert m.metadata["params"]["alpha"] == 0.3 and m.metadata["seed"] == 5
    code, out, _ = run(capsys, "show", "d.csv")
    assert code == 0
    assert "samples       " in out and "in the plane of incidence" in out and "d.slices.png" in out
    png = Path("d.slices.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000


@pytest.mark.parametrize(
    "design,extra",
    [
        ("hemisphere", ["--theta-i", "10,50", "--step", "10"]),
        ("random", ["--n", "500", "--distribution", "cosine"]),
        ("rusinkiewicz", ["--n-theta-h", "10", "--n-theta-d", "8", "--n-phi-d", "8"]),
    ],
)
def test_synth_designs_rgb_and_show_without_in_plane_samples(tmp_path, capsys, design, extra):
    out_csv = tmp_path / f"{design}.csv"
    code, _, err = run(
        capsys,
        "synth",
        "--model",
        "beckmann+ggx",
        "--rgb",
        "--param",
        "ks_g=0.3",
        "--design",
        design,
        *extra,
        "--out",
        str(out_csv),
        "--quiet",
    )
    assert code == 0, err
    m = brdffit.read_csv(out_csv)
    assert m.channels == 3 and m.metadata["design"]["kind"] == design
    code, out, _ = run(capsys, "show", str(out_csv), "--plot", str(tmp_path / "p.png"))
    assert code == 0 and (tmp_path / "p.png").stat().st_size > 10_000 and "r             " in out


def test_convert_instrument_file(tmp_path, capsys):
    out_csv = tmp_path / "chassis.csv"
    code, out, _ = run(capsys, "convert", str(DATA / "starlink_chassis_brdf.csv"), str(out_csv))
    assert code == 0 and "724 mono samples" in out
    m = brdffit.read_csv(out_csv)
    assert len(m) == 724 and m.metadata["format"] == "lumos"
    code, out, _ = run(capsys, "show", str(out_csv), "--no-plot")
    assert code == 0 and "5 … 75 deg" in out


def test_models_table_and_details(capsys):
    code, out, _ = run(capsys, "models")
    assert code == 0
    for name in brdffit.models.names():
        assert f"\n{name} " in out
    code, out, _ = run(capsys, "models", "beckmann+beckmann")
    assert code == 0 and "sigma_1" in out and "w_0" in out and "Walter" in out


BAD = [
    (["synth", "--model", "beckman"], "unknown model 'beckman'; valid models: phong"),
    (["synth", "--param", "sigma"], "parameter 'sigma' is not KEY=VALUE"),
    (["synth", "--param", "sigma=x"], "cannot read 'x' as a number"),
    (["synth", "--param", "alpha=0.2"], "unknown parameter(s) alpha for model beckmann"),
    (["synth", "--param", "sigma=9"], "sigma = 9 is outside its bounds"),
    (["synth", "--noise", "loud=1"], "unknown noise term"),
    (["synth", "--theta-i", "a,b"], "expected comma-separated numbers"),
    (["synth", "--design", "grid"], "invalid choice: 'grid'"),
    (["show", "missing.csv"], "missing.csv:0: no such file"),
    (["frobnicate"], "invalid choice: 'frobnicate'"),
]


@pytest.mark.parametrize("argv,message", BAD)
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)
    try:
        code = main(argv)
    except SystemExit as stop:  # argparse's own errors
        code = stop.code
    err = capsys.readouterr().err
    assert code == 2
    assert message in _one_line_error(err)


def test_bad_file_names_line_and_column(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("theta_i,phi_i,theta_o,phi_o,value\n0,0,10,180,0.5\n0,0,10,180,oops\n")
    code, _, err = run(capsys, "show", str(bad))
    assert code == 2
    assert f"{bad}:3:5: cannot read 'oops' as a number in column 'value'" in _one_line_error(err)


def test_outputs_never_overwrite_without_force(tmp_path, capsys):
    target = tmp_path / "d.csv"
    assert run(capsys, "synth", "--out", str(target), "--quiet")[0] == 0
    before = target.read_bytes()
    code, _, err = run(capsys, "synth", "--out", str(target), "--seed", "9")
    assert code == 2 and "file exists" in _one_line_error(err)
    assert target.read_bytes() == before
    assert run(capsys, "synth", "--out", str(target), "--seed", "9", "--force", "--quiet")[0] == 0
    assert target.read_bytes() != before
    code, _, err = run(capsys, "show", str(target), "--plot", str(target))
    assert code == 2 and "refusing to overwrite the input" in _one_line_error(err)
    assert brdffit.read_csv(target)  # still intact


def test_console_script_end_to_end(tmp_path):
    env = dict(os.environ, PYTHONWARNINGS="error")
    ok = subprocess.run(
        [sys.executable, "-m", "brdffit", "synth", "--out", "x.csv"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert ok.returncode == 0, ok.stderr
    bad = subprocess.run(
        [sys.executable, "-m", "brdffit", "show", "nope.csv"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert bad.returncode == 2 and bad.stderr.strip() == "error: nope.csv:0: no such file"


CONFIGS = Path(__file__).parent.parent.parent / "configs"


@pytest.mark.parametrize("config", sorted(CONFIGS.glob("synth_*.toml")), ids=lambda p: p.name)
def test_shipped_synth_configs_run(tmp_path, capsys, config):
    out_csv = tmp_path / "c.csv"
    code, _, err = run(capsys, "synth", "--config", str(config), "--out", str(out_csv), "--quiet")
    assert code == 0, err
    assert len(brdffit.read_csv(out_csv)) > 500


def test_config_values_and_flag_overrides(tmp_path, capsys):
    config = tmp_path / "c.toml"
    config.write_text(
        '[synth]\nmodel = "ggx"\nseed = 3\n[synth.params]\nalpha = 0.1\nkd = 0.3\n'
        '[synth.design]\nkind = "in_plane"\ntheta_i = [20, 40]\n'
    )
    out_csv = tmp_path / "o.csv"
    code, _, err = run(capsys, "synth", "--config", str(config), "--param", "alpha=0.4", "--out", str(out_csv))
    assert code == 0, err
    m = brdffit.read_csv(out_csv)
    assert m.metadata["params"]["alpha"] == 0.4 and m.metadata["params"]["kd"] == 0.3
    assert m.metadata["seed"] == 3 and sorted(set(m.theta_i)) == [20.0, 40.0]
    config.write_text('[synth.design]\nshape = "x"\n')
    code, _, err = run(capsys, "synth", "--config", str(config))
    assert code == 2 and "unknown key design.shape" in _one_line_error(err)
    config.write_text("model = \n")
    code, _, err = run(capsys, "synth", "--config", str(config))
    assert code == 2 and "invalid TOML" in _one_line_error(err)


EXAMPLES = CONFIGS.parent / "examples"
# the two that fit many models take most of a minute each on 2 cores: slow
LONG_EXAMPLES = {"fit_and_compare.py", "real_materials.py"}


@pytest.mark.parametrize(
    "script",
    [
        pytest.param(path, marks=[pytest.mark.slow] if path.name in LONG_EXAMPLES else [], id=path.name)
        for path in sorted(EXAMPLES.glob("*.py"))
    ],
)
def test_examples_run(tmp_path, script):
    result = subprocess.run([sys.executable, str(script), str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, (script.name, result.stderr[-2000:])


def test_a_bad_cpu_device_count_is_one_line(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("BRDFFIT_CPU_DEVICES", "two")
    with pytest.raises(SystemExit) as stop:
        main(["models"])
    assert stop.value.code == 2
    assert "BRDFFIT_CPU_DEVICES='two'" in _one_line_error(capsys.readouterr().err)


def test_the_cli_splits_the_cpu_into_one_device_per_core(tmp_path):
    """In a fresh process (the split must precede JAX's start): BRDFFIT_CPU_DEVICES=3 gives 3 CPU devices."""
    script = (
        "import jax, sys\nfrom brdffit.cli import main\nmain(['models'])\n"
        "print('devices', len(jax.devices('cpu')), file=sys.stderr)"
    )
    env = {k: v for k, v in os.environ.items() if k != "XLA_FLAGS"} | {"BRDFFIT_CPU_DEVICES": "3"}
    run_ = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=120)
    assert run_.returncode == 0, run_.stderr[-2000:]
    assert "devices 3" in run_.stderr
