"""``brdffit render``: render a fitted BRDF on a sphere or the sample's maps."""

from __future__ import annotations

from pathlib import Path

from ._common import floats

NAME = "render"
HELP = "render a fitted BRDF on a sphere (FIT.json), posterior draws (POSTERIOR_DIR) or maps (MAPS_DIR)"


def add_parser(commands, config_defaults=None) -> None:
    """Register the command on the ``brdffit`` subparsers (``config_defaults``: from ``--config``)."""
    render = commands.add_parser(
        NAME,
        help=HELP,
        description="A quick look: a sphere with the fitted BRDF, a grid of spheres of posterior draws (what "
        "the uncertainty looks like), or the flat sample with its fitted maps, under one directional light. "
        ".exr is linear radiance, .png tone-mapped (one tone map for the whole grid).",
    )
    render.add_argument(
        "source",
        help="a fit JSON (brdffit fit --json), a posterior report folder (brdffit posterior --report) "
        "or a maps folder (brdffit fit-images)",
    )
    render.add_argument("--out", required=True, help="FILE.exr or FILE.png")
    render.add_argument(
        "--light",
        type=floats,
        default=[45.0, 30.0],
        metavar="THETA,PHI",
        help="light zenith and azimuth in degrees (default 45,30)",
    )
    render.add_argument(
        "--size", type=int, default=None, help="sphere image size in pixels (default 256; 128 in a grid)"
    )
    render.add_argument(
        "--draws", type=int, default=None, help="posterior folder: spheres of this many random draws (default 9)"
    )
    render.add_argument("--seed", type=int, default=0, help="posterior folder: which draws (default 0)")
    render.add_argument("--force", action="store_true", help="replace an existing output")
    render.set_defaults(run=run)


def run(args) -> int:
    from ..svbrdf import check_render_output, load_fit, render_maps, render_sphere, write_render

    if len(args.light) != 2:
        raise ValueError("--light takes THETA,PHI in degrees")
    if not 0 <= args.light[0] < 90:
        raise ValueError(f"--light: zenith {args.light[0]:g}° is below the horizon (use 0 ≤ θ < 90)")
    check_render_output(args.out, args.force)
    if args.size is not None and args.size < 8:
        raise ValueError(f"--size {args.size}: use at least 8 pixels")
    source = Path(args.source)
    if args.draws is not None and not (source / "chain.npz").exists():
        raise ValueError(f"{source}: --draws needs a posterior report folder (brdffit posterior --report DIR)")
    if source.is_dir() and ((source / "chain.npz").exists() or (source / "summary.json").exists()):
        from ..sampling import read_posterior
        from ..svbrdf import render_sphere_grid

        count = 9 if args.draws is None else args.draws
        if not 1 <= count <= 400:
            raise ValueError(f"--draws {count}: give 1 to 400 draws")
        stored = read_posterior(source)
        draws = stored.draws(count, args.seed)
        image = render_sphere_grid(stored.model, draws, args.size or 128, tuple(args.light))
        names = [n for n in stored.model.param_names if n in stored.names]
        print(f"{len(draws)} posterior draws of {stored.model.name} from {source}, row by row:")
        for index, params in enumerate(draws, 1):
            print(f"  {index:>3}: " + ", ".join(f"{n}={params[n]:.4g}" for n in names))
    elif source.is_dir():
        from ..models import get
        from ..svbrdf import read_maps

        description, planes = read_maps(source)
        model = get(description["model"], channels=int(description["channels"]), **dict(description["options"]))
        image = render_maps(model, planes, tuple(args.light))
    else:
        model, params = load_fit(source)
        image = render_sphere(model, params, args.size or 256, tuple(args.light))
    write_render(args.out, image, overwrite=args.force)
    print(f"wrote {args.out}")
    return 0
