"""``brdffit convert``: convert an instrument file into brdffit's CSV."""

from __future__ import annotations

NAME = "convert"
HELP = "convert an instrument file into brdffit's CSV"


def add_parser(commands, config_defaults=None) -> None:
    """Register the command on the ``brdffit`` subparsers (``config_defaults``: from ``--config``)."""
    from ..io import FORMATS

    convert = commands.add_parser(NAME, help=HELP)
    convert.add_argument("input", help="instrument file")
    convert.add_argument("output", help="CSV to write")
    convert.add_argument(
        "--from",
        dest="input_format",
        default="lumos",
        choices=sorted(FORMATS),
        help="input convention (default lumos: zenith named phi, signed in-plane zenith)",
    )
    convert.add_argument("--force", action="store_true", help="replace an existing output file")
    convert.set_defaults(run=run)


def run(args) -> int:
    from ..io import read_instrument, write_csv

    measurements = read_instrument(args.input, args.input_format)
    write_csv(measurements, args.output, overwrite=args.force)
    print(f"wrote {args.output}: {len(measurements)} samples from {args.input} ({args.input_format} format)")
    return 0
