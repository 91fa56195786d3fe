"""Reading measurement files, in one run: a large CSV and a MERL ``.binary`` file against numpy, and the peak
memory of ``brdffit show`` for both.

    python benchmarks/bench_read.py [--rows 1000000] [--repeat 3] [--merl-repeat 15] [--memory-repeat 2]

**CSV.** The file is written by ``brdffit.write_csv`` (mono values with
stderr, six columns, shortest round-trip decimals).  ``brdffit.read_csv``
reads it with its checks (header, finiteness, θ range, stderr > 0) and builds
:class:`brdffit.Measurements`; ``numpy.loadtxt`` only parses the numbers.
Best of ``--repeat`` runs each.

**MERL.** The file is a 90 × 90 × 180 table written by ``write_merl``: an
analytic BRDF (Lambertian RGB plus a normalised Blinn–Phong lobe) tabulated at
the cell centres, missing below the horizon as MERL's files are, and 1 % of
the other cells marked missing too, as a measured file has gaps.  brdffit
reads it into ``Measurements`` (header, size and finiteness checked, colour
scales applied, missing and below-horizon cells left out, θi, φi, θo, φo of
the cell centres) with ``read_instrument(path, "merl")`` (the CLI's path, the
default stride (1, 5, 10)) and with ``read_merl_measurements(path,
stride=(1, 1, 1))`` (every cell).  The numpy baseline does, for the same
cells:

    raw = np.fromfile(path, dtype="<f8", offset=12).reshape(3, 90, 90, 180)[:, ::si, ::sj, ::sk]
    rgb = raw.reshape(3, -1).T * (1/1500, 1.15/1500, 1.66/1500)        # (n, 3) BRDF values
    θh, θd, φd = np.meshgrid(((i + ½)/90)² · 90°, (j + ½) · 1°, (k + ½) · 1°, indexing="ij")  # cell centres

(no checks, no missing cells left out, the half/difference angles rather than
θi, φi, θo, φo).  The two are timed alternately, best of ``--merl-repeat``
each; the cell-centre angles brdffit caches per stride are warm after the
first read, whose time is noted apart.

**Memory.** ``brdffit show FILE`` (and ``--no-plot``) runs as a child process
for the 10⁶-row CSV and for the MERL file (``--format merl``); its peak
resident set (``VmHWM`` in ``/proc/self/status``, Linux) is compared with the size of
the file's arrays: the ``nbytes`` of the ``Measurements`` arrays (θi, φi, θo,
φo, values and, where present, stderr and weight; float64).  What the data
costs is the peak less that of a baseline process: the same command on a
10-sample CSV of the same kind (mono with stderr for the CSV, RGB for the
MERL file; off the plane of incidence, so the plot takes the same path) in a
process that has imported the same reader module first.  The baseline holds
the interpreter, numpy, brdffit's CLI, matplotlib (when plotting), an empty
figure's canvas and fonts.  The figure is (peak − baseline peak) ÷ arrays'
bytes, the lowest of ``--memory-repeat`` runs of each; the raw peaks and the
``--no-plot`` figures are in the notes.  Where the peak comes while the file
is read, before matplotlib is imported, the plotting run's figure is the
lower of the two (its baseline holds matplotlib).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import brdffit

sys.path.insert(0, os.path.dirname(__file__))
from _results import Run, alone, compared, note  # noqa: E402

# the child process of a memory measurement: ``brdffit`` (the console script's ``main``) after importing the
# modules named in its second argument; it writes its peak resident set (VmHWM, of its own address space:
# a forked child's ru_maxrss starts at its parent's) to the file named in its first
CHILD = """
import sys
[__import__(name) for name in sys.argv[2].split(",") if name]
from brdffit.cli import main
code = main(sys.argv[3:])
with open("/proc/self/status") as status, open(sys.argv[1], "w") as out:
    out.write(next(line.split()[1] for line in status if line.startswith("VmHWM:")))
sys.exit(code)
"""
MIB = 2**20


def best_of(function, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        started = time.perf_counter()
        function()
        times.append(time.perf_counter() - started)
    return min(times)


def best_of_alternating(first, second, repeat: int) -> tuple[float, float]:
    """Best times of two functions run in turn, so that a change in the machine's load falls on both."""
    times = ([], [])
    for _ in range(repeat):
        for function, kept in zip((first, second), times):
            started = time.perf_counter()
            function()
            kept.append(time.perf_counter() - started)
    return min(times[0]), min(times[1])


def merl_file(path: Path) -> Path:
    """A MERL file of an analytic RGB BRDF: Lambertian + normalised Blinn–Phong (n = 200), 1 % gaps."""
    from brdffit.io import merl

    albedo = np.array([0.3, 0.5, 0.2]) / np.pi
    specular = np.array([0.6, 0.6, 0.6])

    def brdf(wi, wo):
        h = wi + wo
        cos_h = np.clip(h[..., 2] / np.linalg.norm(h, axis=-1), 0.0, 1.0)
        lobe = (200 + 8) / (8 * np.pi) * cos_h**200
        return albedo + specular * lobe[..., None]

    table = merl.tabulate(brdf)
    rgb = table.rgb.copy()
    measured = np.flatnonzero(np.isfinite(rgb[..., 0]).ravel())
    gaps = np.random.default_rng(1).choice(measured, len(measured) // 100, replace=False)
    rgb.reshape(-1, 3)[gaps] = np.nan
    return merl.write_merl(rgb, path, overwrite=True)


def numpy_merl(path, stride):
    """The baseline (the module docstring): read the doubles, scale the stride's cells, their centres' angles."""
    from brdffit.io.merl import SCALE

    si, sj, sk = stride
    raw = np.fromfile(path, dtype="<f8", offset=12).reshape(3, 90, 90, 180)[:, ::si, ::sj, ::sk]
    rgb = raw.reshape(3, -1).T * SCALE
    theta_h = ((np.arange(0, 90, si) + 0.5) / 90) ** 2 * 90.0
    theta_d = np.arange(0, 90, sj) + 0.5
    phi_d = np.arange(0, 180, sk) + 0.5
    return rgb, np.meshgrid(theta_h, theta_d, phi_d, indexing="ij")


def arrays_bytes(measurements) -> int:
    """The bytes of a ``Measurements``' arrays: θi, φi, θo, φo, values, stderr and weight where present."""
    names = ("theta_i", "phi_i", "theta_o", "phi_o", "values", "stderr", "weight")
    return sum(getattr(measurements, name).nbytes for name in names if getattr(measurements, name) is not None)


def peak_rss(arguments, imports: str, folder: Path, repeat: int) -> float:
    """The lowest peak resident set (bytes) of ``repeat`` runs of ``brdffit ARGUMENTS`` as a child process."""
    peaks = []
    report = folder / "peak.txt"
    for _ in range(repeat):
        done = subprocess.run(
            [sys.executable, "-c", CHILD, str(report), imports, *arguments], cwd=folder, stdout=subprocess.DEVNULL
        )
        if done.returncode:
            raise SystemExit(f"brdffit {' '.join(arguments)} failed (exit code {done.returncode})")
        peaks.append(int(report.read_text()) * 1024)  # VmHWM is in kB
    return min(peaks)


def tiny_csv(path: Path, rgb: bool) -> Path:
    """10 samples off the plane of incidence: mono with stderr, or RGB without."""
    n = 10
    values = np.linspace(0.1, 1.0, n)
    measurements = brdffit.Measurements(
        np.linspace(10, 80, n),
        np.zeros(n),
        np.linspace(5, 80, n),
        np.full(n, 90.0),
        np.stack([values, values, values], axis=1) if rgb else values,
        None if rgb else 0.01 * values,
    )
    return brdffit.write_csv(measurements, path, overwrite=True)


def memory(path: Path, arrays: int, imports: str, tiny: Path, folder: Path, repeat: int, fmt=()):
    """Peaks of ``brdffit show`` with and without the plot, their baselines, and (peak − baseline) / arrays."""
    out = {}
    for plot, flags in (("plot", ["--plot", str(folder / "plot.png")]), ("no-plot", ["--no-plot"])):
        peak = peak_rss(["show", str(path), *fmt, *flags], imports, folder, repeat)
        base = peak_rss(["show", str(tiny), *flags], imports, folder, repeat)
        out[plot] = (peak, base, (peak - base) / arrays)
    return out


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=int, default=1_000_000, help="rows in the file (default 10⁶)")
    parser.add_argument("--repeat", type=int, default=3, help="runs of each CSV reader (default 3, best kept)")
    parser.add_argument("--merl-repeat", type=int, default=15, help="runs of each MERL reader (default 15)")
    parser.add_argument("--memory-repeat", type=int, default=2, help="runs of each memory process (default 2)")
    args = parser.parse_args(argv)
    started = Run.now()
    rng = np.random.default_rng(0)
    n = args.rows
    values = rng.lognormal(size=n) * 0.1
    measurements = brdffit.Measurements(
        rng.uniform(0, 85, n), np.zeros(n), rng.uniform(0, 85, n), rng.uniform(0, 360, n), values, 0.01 * values
    )
    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        path = folder / "large.csv"
        brdffit.write_csv(measurements, path)
        size_mb = path.stat().st_size / 1e6
        read = brdffit.read_csv(path)
        assert np.array_equal(read.values, measurements.values) and np.array_equal(read.stderr, measurements.stderr)
        csv_arrays = arrays_bytes(read)
        del read
        t_brdffit = best_of(lambda: brdffit.read_csv(path), args.repeat)
        t_numpy = best_of(lambda: np.loadtxt(path, delimiter=",", skiprows=1), args.repeat)
        # the cell-by-cell reader that reports file:line:column, used when a row is not valid (once)
        from brdffit.io.csv import _header, _read_lines

        lines = path.read_text(encoding="utf-8").splitlines()
        start, header, _, _ = _header(path, lines)
        t_lines = best_of(lambda: _read_lines(path, lines, start, header), 1)

        # -- MERL ---------------------------------------------------------------------------------
        from brdffit.io import merl, read_instrument

        binary = merl_file(folder / "analytic.binary")
        binary_mb = binary.stat().st_size / 1e6
        merl._centre_angles.cache_clear()
        t_first = best_of(lambda: read_instrument(binary, "merl"), 1)  # the cell-centre angles not yet cached
        default = read_instrument(binary, "merl")
        every = merl.read_merl_measurements(binary, stride=(1, 1, 1))
        assert len(every) == len(merl.to_measurements(merl.read_merl(binary), stride=(1, 1, 1)))
        merl_arrays = arrays_bytes(default)
        t_default, t_numpy_default = best_of_alternating(
            lambda: read_instrument(binary, "merl"), lambda: numpy_merl(binary, merl.DEFAULT_STRIDE), args.merl_repeat
        )
        t_every, t_numpy_every = best_of_alternating(
            lambda: merl.read_merl_measurements(binary, stride=(1, 1, 1)),
            lambda: numpy_merl(binary, (1, 1, 1)),
            args.merl_repeat,
        )
        t_table = best_of(lambda: merl.to_measurements(merl.read_merl(binary), stride=(1, 1, 1)), args.merl_repeat)

        # -- memory of brdffit show --------------------------------------------------------------
        csv_memory = memory(
            path, csv_arrays, "", tiny_csv(folder / "tiny_mono.csv", rgb=False), folder, args.memory_repeat
        )
        merl_memory = memory(
            binary,
            merl_arrays,
            "brdffit.io.merl",
            tiny_csv(folder / "tiny_rgb.csv", rgb=True),
            folder,
            args.memory_repeat,
            fmt=("--format", "merl"),
        )

    ratio_default, ratio_every = t_numpy_default / t_default, t_numpy_every / t_every
    print(f"file                 {n:,} rows, {size_mb:.1f} MB")
    print(f"brdffit.read_csv     {t_brdffit:8.2f} s")
    print(f"numpy.loadtxt        {t_numpy:8.2f} s")
    print(f"line-by-line reader  {t_lines:8.2f} s   (the fallback for a file with an error; once)")
    print(f"ratio numpy / brdffit {t_numpy / t_brdffit:6.2f}×  (the target: ≥ 0.5, within 2× of numpy)")
    for what, t, t_base, ratio in (
        ("stride 1,5,10", t_default, t_numpy_default, ratio_default),
        ("every cell   ", t_every, t_numpy_every, ratio_every),
    ):
        print(f"MERL, {what} {t * 1e3:8.1f} ms  numpy {t_base * 1e3:6.1f} ms  ratio {ratio:.2f}×  (the target: ≥ 0.5)")
    print(f"MERL, first read     {t_first * 1e3:8.1f} ms  (cell-centre angles computed)")
    print(f"to_measurements(read_merl(...), every cell) {t_table * 1e3:.1f} ms")
    for what, arrays, result in (("CSV", csv_arrays, csv_memory), ("MERL", merl_arrays, merl_memory)):
        for plot, (peak, base, ratio) in result.items():
            print(
                f"show {what:<4} {plot:<8} peak {peak / MIB:7.1f} MiB, baseline {base / MIB:6.1f} MiB, "
                f"arrays {arrays / MIB:6.2f} MiB: {ratio:5.2f}×  (the target: ≤ 3×)"
            )

    within = "≥ 0.5: within 2× of numpy"
    merl_default = compared(
        f"time to read a MERL .binary file into Measurements, the CLI stride 1,5,10 ({len(default):,} samples)",
        t_default,
        "s",
        "numpy: fromfile, colour scales, cell-centre angles of the same cells",
        t_numpy_default,
        ratio_default,
    )
    merl_default["target"] = {"text": within, "met": bool(ratio_default >= 0.5)}
    merl_every = compared(
        f"time to read a MERL .binary file into Measurements, every cell ({len(every):,} samples)",
        t_every,
        "s",
        "numpy: fromfile, colour scales, cell-centre angles of the same cells",
        t_numpy_every,
        ratio_every,
    )
    merl_every["target"] = {"text": within, "met": bool(ratio_every >= 0.5)}
    peak = "peak memory of brdffit show FILE (less a 10-sample file's), in multiples of the file's arrays"
    run = Run(
        "bench_read",
        f"Reading a {n:,}-row measurement CSV ({size_mb:.0f} MB): brdffit.read_csv (parse, checks, Measurements) "
        "against numpy.loadtxt (parse only) of the same file, best of "
        f"{args.repeat}; a MERL .binary file into Measurements against numpy reading the same doubles, best of "
        f"{args.merl_repeat}; and the peak memory of brdffit show for both files",
        started,
    )
    run.write(
        [
            compared("time to read the file", t_brdffit, "s", "numpy.loadtxt", t_numpy, t_numpy / t_brdffit),
            merl_default,
            merl_every,
            alone(f"{peak}: the {n:,}-row CSV", csv_memory["plot"][2], "×", "≤ 3×", csv_memory["plot"][2] <= 3),
            alone(f"{peak}: the MERL file", merl_memory["plot"][2], "×", "≤ 3×", merl_memory["plot"][2] <= 3),
        ],
        [
            note("rows", n),
            note("file size", round(size_mb, 1), "MB"),
            note("the line-by-line reader (the fallback that names file:line:column), once", round(t_lines, 2), "s"),
            note("MERL file size", round(binary_mb, 1), "MB"),
            note("MERL, the first read_instrument (cell-centre angles computed, then cached)", t_first * 1e3, "ms"),
            note("MERL, to_measurements(read_merl(path), every cell) (the whole table held)", t_table * 1e3, "ms"),
            *(
                entry
                for what, arrays, result in (("CSV", csv_arrays, csv_memory), ("MERL", merl_arrays, merl_memory))
                for entry in (
                    note(f"the {what} file's Measurements arrays", round(arrays / MIB, 2), "MiB"),
                    *(
                        note(
                            f"brdffit show, {what}{flag}: peak {peak_bytes / MIB:.1f} MiB, baseline", base / MIB, "MiB"
                        )
                        for flag, (peak_bytes, base, _) in zip(("", " --no-plot"), result.values())
                    ),
                    note(f"brdffit show --no-plot, {what}: (peak − baseline) ÷ arrays", result["no-plot"][2], "×"),
                )
            ),
        ],
    )


if __name__ == "__main__":
    main()
