"""Peak memory of ``brdffit fit-images`` on large synthetic stacks: 1024² and 4096² texels under 12 lights.

    python benchmarks/bench_texel_memory.py [--sizes 1024,4096] [--model beckmann]

For each size, the stack is synthesised (a block of rows at a time, as
``brdffit synth-images`` does), then ``brdffit fit-images`` runs as a process
of its own and its peak resident size is read from the kernel
(``os.wait4``'s ``ru_maxrss``), with its wall time and throughput.  The
baseline, in a process of its own at the smallest size, builds the whole
stack's problems at once (``read_stack`` + ``stack_problems``, what
``fit-images`` held before it read the texels a block at a time), without
fitting them: a lower bound of that path's peak.  Also printed: the bytes of
the whole-stack problems at each size (ωi, ωo, y, factor, offset, slope:
float64), and of the result arrays, which every run holds.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from _results import Run, alone, compared, counts, note

from brdffit.svbrdf import read_exr
from data_synth.images import write_stack

LIGHTS = 12
WHOLE_STACK = """
import sys
from brdffit.svbrdf import load_stack, read_stack, stack_problems
stack = load_stack(sys.argv[1])
problems = stack_problems(stack, read_stack(stack)[0])
print(len(problems))
"""


def _peak_of(command: list[str]) -> tuple[float, float, int, str]:
    """(wall s, peak resident MB, exit code, stdout) of ``command`` as a child process."""
    started = time.perf_counter()
    child = subprocess.Popen(command, stdout=subprocess.PIPE, text=True)
    out = child.stdout.read()
    _, status, usage = os.wait4(child.pid, 0)
    child.returncode = os.waitstatus_to_exitcode(status)
    return time.perf_counter() - started, usage.ru_maxrss / 1024, child.returncode, out


def _whole_problems_mb(texels: int, channels: int = 1) -> float:
    per_texel = LIGHTS * (3 + 3 + 4 * channels) * 8  # ωi, ωo (3 each); y, factor, offset, slope (C each)
    return texels * per_texel / 2**20


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="1024,4096", help="texels along each side, comma-separated")
    parser.add_argument("--model", default="beckmann", help="model (default beckmann)")
    args = parser.parse_args()
    sizes = sorted(int(s) for s in args.sizes.split(","))
    started_run = Run.now()
    figures, notes = [], []
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        for size in sizes:
            texels = size * size
            started = time.perf_counter()
            toml = write_stack(folder / f"stack_{size}", args.model, size=size)
            t_synth = time.perf_counter() - started
            print(f"{size}²: synthesised in {t_synth:.1f} s", flush=True)
            maps = folder / f"maps_{size}"
            command = [sys.executable, "-m", "brdffit", "fit-images", str(toml), "--model", args.model]
            wall, peak, code, out = _peak_of(command + ["--out", str(maps), "--quiet"])
            if code not in (0, 3):
                raise SystemExit(f"brdffit fit-images exited {code} at {size}²")
            described = json.loads((maps / "maps.json").read_text())
            truth = read_exr(folder / f"stack_{size}" / "truth.exr")
            fitted = read_exr(maps / "params.exr")
            roughness = [n for n in described["parameters"] if n not in ("kd", "ks")][0]
            error = np.abs(fitted[roughness] / truth[roughness] - 1)
            result_mb = sum(a.nbytes for a in fitted.values()) / 2**20
            print(
                f"{size}²: fit-images {wall:.1f} s ({texels / wall:,.0f} texels/s), peak resident {peak:,.0f} MB; "
                f"whole-stack problems would be {_whole_problems_mb(texels):,.0f} MB; "
                f"status {described['status_counts']}; {roughness} median |error| {np.median(error):.2%}",
                flush=True,
            )
            if size == sizes[0]:
                b_wall, b_peak, b_code, _ = _peak_of([sys.executable, "-c", WHOLE_STACK, str(toml)])
                if b_code:
                    raise SystemExit(f"the whole-stack baseline exited {b_code}")
                print(f"{size}²: whole-stack problems built in {b_wall:.1f} s, peak resident {b_peak:,.0f} MB")
                figures.append(
                    compared(
                        f"peak resident memory, {size}² texels (brdffit: the whole fit)",
                        peak,
                        "MB",
                        "read_stack + stack_problems of the whole stack, not fitted",
                        b_peak,
                        b_peak / peak,
                        "baseline peak ÷ brdffit peak",
                    )
                )
            else:
                figures.append(alone(f"peak resident memory, {size}² texels (the whole fit)", peak, "MB"))
            figures.append(alone(f"fit-images as a process, {size}² texels", wall, "s"))
            figures.append(alone(f"fit-images throughput, {size}² texels", texels / wall, "texels/s"))
            notes += [
                note(f"{size}²: synthesising the stack", t_synth, "s"),
                note(f"{size}²: the whole stack's problems (float64), never built", _whole_problems_mb(texels), "MB"),
                note(f"{size}²: the maps' float32 planes", result_mb, "MB"),
                note(f"{size}²: status", counts(described["status_counts"])),
                note(f"{size}²: {roughness} median |error| against the truth map", 100 * float(np.median(error)), "%"),
            ]
            for path in (folder / f"stack_{size}").iterdir():  # room on the disk for the next size
                path.unlink()
    Run(
        "bench_texel_memory",
        f"brdffit fit-images on synthetic stacks of {', '.join(f'{s}²' for s in sizes)} texels × {LIGHTS} lights "
        f"({args.model}), each a process of its own: its peak resident memory (kernel's ru_maxrss) and time",
        started_run,
    ).write(figures, notes)


if __name__ == "__main__":
    main()
