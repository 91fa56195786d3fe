"""Reading a large measurement CSV: ``brdffit.read_csv`` against ``numpy.loadtxt`` of the same file, in one run.

    python benchmarks/bench_read.py [--rows 1000000] [--repeat 3]

The file is written by ``brdffit.write_csv`` (mono values with stderr, six
columns, shortest round-trip decimals).  ``brdffit.read_csv`` reads it with
its checks (header, finiteness, θ range, stderr > 0) and builds
:class:`brdffit.Measurements`; ``numpy.loadtxt`` only parses the numbers.
Best of ``--repeat`` runs each.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import brdffit

sys.path.insert(0, os.path.dirname(__file__))
from _results import Run, compared, note  # noqa: E402


def best_of(function, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        started = time.perf_counter()
        function()
        times.append(time.perf_counter() - started)
    return min(times)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=int, default=1_000_000, help="rows in the file (default 10⁶)")
    parser.add_argument("--repeat", type=int, default=3, help="runs of each reader (default 3, best kept)")
    args = parser.parse_args(argv)
    started = Run.now()
    rng = np.random.default_rng(0)
    n = args.rows
    values = rng.lognormal(size=n) * 0.1
    measurements = brdffit.Measurements(
        rng.uniform(0, 85, n), np.zeros(n), rng.uniform(0, 85, n), rng.uniform(0, 360, n), values, 0.01 * values
    )
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "large.csv"
        brdffit.write_csv(measurements, path)
        size_mb = path.stat().st_size / 1e6
        read = brdffit.read_csv(path)
        assert np.array_equal(read.values, measurements.values) and np.array_equal(read.stderr, measurements.stderr)
        t_brdffit = best_of(lambda: brdffit.read_csv(path), args.repeat)
        t_numpy = best_of(lambda: np.loadtxt(path, delimiter=",", skiprows=1), args.repeat)
        # the cell-by-cell reader that reports file:line:column, used when a row is not valid (once)
        from brdffit.io.csv import _header, _read_lines

        lines = path.read_text(encoding="utf-8").splitlines()
        start, header, _, _ = _header(path, lines)
        t_lines = best_of(lambda: _read_lines(path, lines, start, header), 1)
    print(f"file                 {n:,} rows, {size_mb:.1f} MB")
    print(f"brdffit.read_csv     {t_brdffit:8.2f} s")
    print(f"numpy.loadtxt        {t_numpy:8.2f} s")
    print(f"line-by-line reader  {t_lines:8.2f} s   (the fallback for a file with an error; once)")
    print(f"ratio numpy / brdffit {t_numpy / t_brdffit:6.2f}×  (the target: ≥ 0.5, within 2× of numpy)")
    run = Run(
        "bench_read",
        f"Reading a {n:,}-row measurement CSV ({size_mb:.0f} MB): brdffit.read_csv (parse, checks, Measurements) "
        "against numpy.loadtxt (parse only) of the same file, best of "
        f"{args.repeat}",
        started,
    )
    run.write(
        [compared("time to read the file", t_brdffit, "s", "numpy.loadtxt", t_numpy, t_numpy / t_brdffit)],
        [
            note("rows", n),
            note("file size", round(size_mb, 1), "MB"),
            note("the line-by-line reader (the fallback that names file:line:column), once", round(t_lines, 2), "s"),
        ],
    )


if __name__ == "__main__":
    main()
