"""``brdffit fit-images``: fit every texel of an image stack; write parameter maps."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from ._common import fail, key_values, option_value

NAME = "fit-images"
HELP = "fit every texel of an image stack; write parameter maps (EXR + PNG previews)"


def add_parser(commands, config_defaults=None) -> None:
    """Register the command on the ``brdffit`` subparsers (``config_defaults``: from ``--config``)."""
    from .._choices import DEFAULT_CHUNK, LOSSES

    images = commands.add_parser(
        NAME,
        help=HELP,
        description="Fit a model to every texel of a stack of images of a flat sample (EXR, HDR, TIFF or PNG "
        "through OpenImageIO), each under its own light, as described by STACK.toml (see docs/batches.md). Writes "
        "DIR/params.exr (one named channel per parameter, NAME.stderr, status, reduced_chi2), DIR/maps.json "
        "and DIR/previews/*.png. Exit code 3 when some texels did not converge.",
    )
    images.add_argument("stack", help="stack description (TOML)")
    images.add_argument("--model", default="beckmann", help="model (default beckmann; RGB images fit RGB models)")
    images.add_argument(
        "--loss",
        choices=LOSSES,
        default=None,
        help="residual form (default: chi2 when the stack has [noise], else log)",
    )
    images.add_argument("--fix", action="append", metavar="NAME=VALUE", help="hold a parameter, e.g. f0=0.04")
    images.add_argument("--option", action="append", metavar="NAME=VALUE", help="model option")
    images.add_argument(
        "--chunk", type=int, default=DEFAULT_CHUNK, help=f"texels per vmapped chunk (default {DEFAULT_CHUNK})"
    )
    images.add_argument("--out", required=True, help="maps folder to write (never replaced without --force)")
    images.add_argument(
        "--checkpoint",
        metavar="DIR",
        help="save each finished block of texels in DIR (a new folder), so that a killed run can be resumed",
    )
    images.add_argument("--resume", action="store_true", help="continue the run saved in --checkpoint DIR")
    images.add_argument(
        "--block",
        type=int,
        default=None,
        metavar="TEXELS",
        help="texels fitted (and, with --checkpoint, saved) at a time; memory follows it (default 65536)",
    )
    images.add_argument("--force", action="store_true", help="replace an existing maps folder")
    images.add_argument("--quiet", action="store_true", help="no progress bar")
    images.set_defaults(run=run)


def run(args) -> int:
    import numpy as np

    from ..batch import DEFAULT_BLOCK_PROBLEMS, NO_DATA, NOT_CONVERGED, compile_choice, fit_batch, fit_in_blocks
    from ..svbrdf import StackTexels, load_stack, write_maps

    out = Path(args.out)
    if out.exists() and not args.force:
        raise ValueError(f"{out}: already exists (use --force to replace it)")
    if args.resume and not args.checkpoint:
        raise ValueError("--resume needs --checkpoint DIR (the folder of the run to continue)")
    if args.block is not None and args.block < 1:
        raise ValueError(f"--block must be ≥ 1 texel, not {args.block}")
    stack = load_stack(args.stack)
    if out.resolve() == stack.path.parent.resolve() or any(out.resolve() == f.parent for f in stack.files):
        raise ValueError(f"{out}: refusing to write the maps into the folder of the input images")
    options = key_values(args.option, "--option", str)
    settings: dict[str, Any] = dict(
        fix=key_values(args.fix, "--fix"),
        chunk_size=args.chunk,
        options={k: option_value(v) for k, v in options.items()},
    )
    # the texels are read and fitted a block at a time: only a block's rows and problems are held
    with StackTexels(stack, loss=args.loss) as texels:
        height, width = texels.height, texels.width
        if not args.quiet:
            print(
                f"{stack.path}: {len(stack.files)} images of {width}×{height} texels, {texels.channels} "
                f"channel(s); fitting {args.model} to {width * height:,} texels (loss {texels.loss})",
                file=sys.stderr,
            )
        # compiled for the whole stack's size, not a block's
        settings["compile_for"] = compile_choice("auto", width * height)
        fingerprint = dict(model=args.model, loss=texels.loss, **settings, width=width, height=height)
        result = fit_in_blocks(
            texels,
            lambda block: fit_batch(block, args.model, progress=False, **settings),
            block_problems=args.block or DEFAULT_BLOCK_PROBLEMS,
            checkpoint=args.checkpoint,
            resume=args.resume,
            fingerprint=fingerprint,
            progress=not args.quiet,
        )
    if result.statistics["resumed_blocks"] and not args.quiet:
        print(
            f"resumed: {result.statistics['resumed_blocks']} of {result.statistics['blocks']} blocks "
            f"from {args.checkpoint}",
            file=sys.stderr,
        )
    write_maps(out, result, height, width, source=str(stack.path), overwrite=args.force)
    print(result.summary())
    print(f"wrote {out}/params.exr, {out}/maps.json and {out}/previews/")
    failed = int(np.sum(np.isin(result.status, (NOT_CONVERGED, NO_DATA))))
    if failed:
        return fail(f"{failed} texel(s) did not converge (status map: {out}/previews/status.png)") and 3
    return 0
