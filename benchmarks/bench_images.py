"""A whole SVBRDF stack: synthesize SIZE × SIZE texels under 12 lights, fit every texel, report the time.

    python benchmarks/bench_images.py [--size 512] [--model beckmann] [--devices N]

Times (after a small warm-up stack has compiled the solver for the same
chunk shapes): reading the stack through OpenImageIO and building the
problems, ``fit_batch`` over all texels, and writing the maps; prints fits/s,
the status counts, the roughness error against the truth map and the peak
resident memory of the process.
"""

from __future__ import annotations

import argparse
import resource
import tempfile
import time
from pathlib import Path

import numpy as np
from _results import Run, alone, counts, note

import brdffit
from brdffit.svbrdf import load_stack, read_exr, read_stack, stack_problems, write_maps
from data_synth.images import write_stack


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=512, help="texels along each side (default 512)")
    parser.add_argument("--model", default="beckmann", help="model (default beckmann)")
    parser.add_argument(
        "--devices", type=int, default=None, help="JAX CPU devices, as the CLI sets them (default: one per core)"
    )
    args = parser.parse_args()
    started_run = Run.now()
    devices = brdffit.use_cpu_cores(args.devices)
    print(f"{devices} JAX CPU device(s)")

    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        warm = write_stack(folder / "warm", args.model, size=64)
        brdffit.fit_batch(stack_problems(load_stack(warm), read_stack(load_stack(warm))[0]), args.model)

        started = time.perf_counter()
        toml = write_stack(folder / "stack", args.model, size=args.size)
        t_synth = time.perf_counter() - started
        print(f"synthesized {args.size}×{args.size} texels × 12 lights in {t_synth:.1f} s")

        started = time.perf_counter()
        stack = load_stack(toml)
        images, _ = read_stack(stack)
        problems = stack_problems(stack, images)
        t_read = time.perf_counter() - started
        started = time.perf_counter()
        result = brdffit.fit_batch(problems, args.model, progress=True)
        t_fit = time.perf_counter() - started
        started = time.perf_counter()
        write_maps(folder / "maps", result, args.size, args.size)
        t_write = time.perf_counter() - started

        truth = read_exr(folder / "stack" / "truth.exr")
        roughness = [n for n in result.names if n not in ("kd", "ks")][0]
        error = np.abs(result[roughness].reshape(args.size, args.size) / truth[roughness] - 1)
        texels = args.size * args.size
        print(f"read + problems   {t_read:7.2f} s")
        print(f"fit_batch         {t_fit:7.2f} s   {texels / t_fit:10,.0f} fits/s   status {result.status_counts()}")
        print(f"write maps        {t_write:7.2f} s")
        print(
            f"total             {t_read + t_fit + t_write:7.2f} s for {texels:,} texels "
            f"(target: under 60 s for 512×512)"
        )
        print(f"{roughness}: median |error| {np.median(error):.2%}, max {error.max():.2%}")
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        print(f"peak resident memory {peak:.0f} MB")

    total = t_read + t_fit + t_write
    target = {"target": "under 60 s for 512×512", "met": total < 60} if args.size == 512 else {}
    run = Run(
        "bench_images",
        f"A whole synthetic SVBRDF stack ({args.size}×{args.size} texels × 12 lights, "
        f"{args.model}): read it, fit every texel with brdffit.fit_batch, write the maps",
        started_run,
    )
    run.write(
        [
            alone("read the stack + build the problems", t_read, "s"),
            alone("fit_batch over every texel (compiled on a warm-up stack)", t_fit, "s"),
            alone("fit_batch throughput", texels / t_fit, "fits/s"),
            alone("write the maps", t_write, "s"),
            alone(f"total for {texels:,} texels", total, "s", **target),
        ],
        [
            note("texels", texels),
            note("JAX CPU devices", devices),
            note("synthesizing the stack", t_synth, "s"),
            note("status", counts(result.status_counts())),
            note(f"{roughness}: median |error| against the truth map", 100 * float(np.median(error)), "%"),
            note(f"{roughness}: max |error| against the truth map", 100 * float(error.max()), "%"),
            note("peak resident memory of the process", peak, "MB"),
        ],
    )


if __name__ == "__main__":
    main()
