"""``brdffit render``: render a fitted BRDF on a sphere or the sample's maps."""

from __future__ import annotations

from pathlib import Path

from ._common import floats

NAME = "render"
HELP = "render a fitted BRDF on a sphere (FIT.json) or the sample's maps (MAPS_DIR)"


def add_parser(commands, config_defaults=None) -> None:
    """Register the command on the ``brdffit`` subparsers (``config_defaults``: from ``--config``)."""
    render = commands.add_parser(
        NAME,
        help=HELP,
        description="A quick look: a sphere with the fitted BRDF, or the flat sample with its fitted maps, "
        "under one directional light. .exr is linear radiance, .png tone-mapped.",
    )
    render.add_argument("source", help="a fit JSON (brdffit fit --json) or a maps folder (brdffit fit-images)")
    render.add_argument("--out", required=True, help="FILE.exr or FILE.png")
    render.add_argument(
        "--light",
        type=floats,
        default=[45.0, 30.0],
        metavar="THETA,PHI",
        help="light zenith and azimuth in degrees (default 45,30)",
    )
    render.add_argument("--size", type=int, default=256, help="sphere image size in pixels (default 256)")
    render.add_argument("--force", action="store_true", help="replace an existing output")
    render.set_defaults(run=run)


def run(args) -> int:
    from ..svbrdf import load_fit, render_maps, render_sphere, write_render

    if len(args.light) != 2:
        raise ValueError("--light takes THETA,PHI in degrees")
    if not 0 <= args.light[0] < 90:
        raise ValueError(f"--light: zenith {args.light[0]:g}° is below the horizon (use 0 ≤ θ < 90)")
    source = Path(args.source)
    if source.is_dir():
        from ..models import get
        from ..svbrdf import read_maps

        description, planes = read_maps(source)
        model = get(description["model"], channels=int(description["channels"]), **dict(description["options"]))
        image = render_maps(model, planes, tuple(args.light))
    else:
        model, params = load_fit(source)
        image = render_sphere(model, params, args.size, tuple(args.light))
    write_render(args.out, image, overwrite=args.force)
    print(f"wrote {args.out}")
    return 0
