"""Start-up: the commands that need no JAX do not import it, and the lazy public API resolves every name."""

import subprocess
import sys

import pytest

import brdffit

PROBE = """
import sys
from brdffit.cli import main
try:
    code = main(sys.argv[1:])
except SystemExit as exit:  # --help and --version exit through argparse
    code = exit.code
heavy = sorted(m for m in ("jax", "optimistix", "equinox", "scipy", "matplotlib") if m in sys.modules)
print("IMPORTED", ",".join(heavy) or "-", "CODE", code)
"""


def _imported(*argv, cwd=None):
    run = subprocess.run(
        [sys.executable, "-c", PROBE, *argv], capture_output=True, text=True, timeout=120, cwd=cwd, check=False
    )
    last = run.stdout.strip().splitlines()[-1].split()
    assert last[0] == "IMPORTED" and last[3] == "0", run.stdout + run.stderr
    return set() if last[1] == "-" else set(last[1].split(","))


@pytest.fixture(scope="module")
def measurement_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("startup") / "m.csv"
    theta = [10.0, 20.0, 30.0, 40.0]
    m = brdffit.Measurements(theta, [0.0] * 4, theta, [180.0] * 4, [0.5, 0.4, 0.3, 0.2], [0.01] * 4)
    brdffit.write_csv(m, path)
    return path


@pytest.mark.parametrize(
    "argv",
    [
        ("--help",),
        ("--version",),
        ("models",),
        ("models", "beckmann+ggx"),
        ("synth", "--help"),
        ("convert", "--help"),
        ("fit", "--help"),
        ("fit-images", "--help"),
        ("posterior", "--help"),
    ],
    ids=" ".join,
)
def test_commands_that_need_no_jax_do_not_import_it(argv):
    assert _imported(*argv) == set()


def test_show_without_a_plot_imports_neither_jax_nor_matplotlib(measurement_file):
    assert _imported("show", str(measurement_file), "--no-plot") == set()


def test_show_with_a_plot_imports_matplotlib_only(measurement_file, tmp_path):
    assert _imported("show", str(measurement_file), "--plot", str(tmp_path / "m.png")) == {"matplotlib"}
    assert (tmp_path / "m.png").stat().st_size > 0


def test_import_brdffit_and_read_a_file_without_jax(measurement_file):
    code = f"import sys, brdffit; m = brdffit.read_csv({str(measurement_file)!r}); print(len(m), 'jax' in sys.modules)"
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    assert run.stdout.split() == ["4", "False"]


@pytest.mark.parametrize("module", [brdffit, brdffit.models], ids=lambda m: m.__name__)
def test_every_public_name_resolves(module):
    for name in module.__all__:
        assert getattr(module, name) is not None, name
    assert set(module.__all__) <= set(dir(module))
    with pytest.raises(AttributeError, match="no attribute 'not_a_name'"):
        module.not_a_name  # noqa: B018


def test_the_executable_keeps_its_output_and_exit_code_after_jax_started(tmp_path):
    """``brdffit.cli.console`` leaves with ``os._exit`` once JAX's backend is up: output and code are kept."""
    code = (
        "import atexit, sys, jax\n"
        "jax.devices()\n"
        "atexit.register(lambda: print('handler ran', flush=True))\n"
        "from brdffit.cli import console\n"
        f"sys.argv = ['brdffit', 'show', {str(tmp_path / 'missing.csv')!r}]\n"
        "print('before', end='')\n"  # unflushed: console must flush it
        "console()\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=False)
    assert run.returncode == 2, run.stderr
    assert run.stdout.startswith("before") and "handler ran" in run.stdout
    assert "missing.csv" in run.stderr and "Traceback" not in run.stderr
