"""``brdffit show``: summarise a measurement file and plot its in-plane slices."""

from __future__ import annotations

from pathlib import Path

from ._common import add_format_argument, read

NAME = "show"
HELP = "summarise a measurement file and plot its in-plane slices"


def add_parser(commands, config_defaults=None) -> None:
    """Register the command on the ``brdffit`` subparsers (``config_defaults``: from ``--config``)."""
    show = commands.add_parser(NAME, help=HELP)
    show.add_argument("file", help="measurement file: brdffit CSV or any format of --format")
    add_format_argument(show)
    show.add_argument("--plot", help="PNG to write (default: FILE's name with .slices.png, here)")
    show.add_argument("--no-plot", action="store_true", help="print the summary only")
    show.set_defaults(run=run)


def run(args) -> int:
    from ..report import plot_slices, summarize

    measurements = read(args.file, args.format, args.to_rgb)
    print(summarize(measurements))
    if not args.no_plot:
        target = Path(args.plot) if args.plot else Path(Path(args.file).stem + ".slices.png")
        plot_slices(measurements, target, protect=[args.file])
        print(f"plot          {target}")
    return 0
