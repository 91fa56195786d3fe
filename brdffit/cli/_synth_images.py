"""``brdffit synth-images``: render a synthetic image stack of known parameter maps."""

from __future__ import annotations

NAME = "synth-images"
HELP = "render a synthetic image stack of known parameter maps (with noise)"


def add_parser(commands, config_defaults=None) -> None:
    """Register the command on the ``brdffit`` subparsers (``config_defaults``: from ``--config``)."""
    synth_images = commands.add_parser(
        NAME,
        help=HELP,
        description="Render a flat sample with known parameter maps (roughness ramps along x, kd along y, ks in "
        "checks) under N directional lights, seen by a point camera: writes the images, stack.toml and "
        "truth.exr into DIR.",
    )
    synth_images.add_argument("--model", default="beckmann", help="model (default beckmann)")
    synth_images.add_argument("--rgb", action="store_true", help="RGB images and an RGB model")
    synth_images.add_argument("--size", type=int, default=64, help="texels along each side (default 64)")
    synth_images.add_argument("--lights", type=int, default=12, help="number of lights (default 12)")
    synth_images.add_argument("--noise", type=float, default=0.01, help="relative noise (default 0.01)")
    synth_images.add_argument(
        "--format", default="exr", choices=["exr", "hdr", "tif", "png"], help="image format (default exr)"
    )
    synth_images.add_argument("--seed", type=int, default=0, help="noise seed (default 0)")
    synth_images.add_argument("--out", required=True, help="stack folder to write")
    synth_images.add_argument("--force", action="store_true", help="replace an existing folder")
    synth_images.set_defaults(run=run)


def run(args) -> int:
    from data_synth.images import default_lights, write_stack

    if args.size < 2 or args.lights < 3:
        raise ValueError("--size must be ≥ 2 and --lights ≥ 3")
    path = write_stack(
        args.out,
        args.model,
        lights=default_lights(args.lights),
        relative_noise=args.noise,
        seed=args.seed,
        image_format=args.format,
        size=args.size,
        channels=3 if args.rgb else 1,
        overwrite=args.force,
    )
    print(f"wrote {path} ({args.lights} {args.format} images of {args.size}×{args.size}) and truth.exr")
    return 0
