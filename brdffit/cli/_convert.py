"""``brdffit convert``: convert a measurement file between any two formats brdffit reads and writes."""

from __future__ import annotations

from ._common import add_format_argument

NAME = "convert"
HELP = "convert a measurement file between formats (CSV, ASTM, ALTA, Zemax, UTIA, …)"


def add_parser(commands, config_defaults=None) -> None:
    """Register the command on the ``brdffit`` subparsers (``config_defaults``: from ``--config``)."""
    convert = commands.add_parser(
        NAME,
        help=HELP,
        description="Read IN in any format brdffit reads and write OUT in a format it writes; each is recognised "
        "from the file (IN) or the extension (OUT) unless --from / --to name it.",
    )
    convert.add_argument("input", help="measurement file to read")
    convert.add_argument("output", help="file to write (never the input; an existing file only with --force)")
    add_format_argument(convert, "--from", "input_format", "input")
    add_format_argument(convert, "--to", "output_format", "output")
    convert.add_argument("--force", action="store_true", help="replace an existing output file")
    convert.set_defaults(run=run)


def run(args) -> int:
    from ..io import FORMATS, detect, write_measurements
    from ._common import read

    target = detect(args.output, for_writing=True) if args.output_format == "auto" else FORMATS[args.output_format]
    if target.writer is None and target.table_writer is not None:
        return _convert_table(args, target)
    measurements = read(args.input, args.input_format, args.to_rgb)
    source = measurements.metadata.get("format") or (
        detect(args.input).name if args.input_format == "auto" else args.input_format
    )
    write_measurements(measurements, args.output, target.name, overwrite=args.force)
    print(
        f"wrote {args.output}: {len(measurements)} {measurements.kind} samples "
        f"from {args.input} ({source} → {target.name})"
    )
    dropped = [name for name in ("stderr", "weight") if getattr(measurements, name) is not None]
    lost = [name for name in dropped if name not in target.keeps]
    if lost:
        print(f"note: {target.title} files hold no {' or '.join(lost)}: not written")
    return 0


def _convert_table(args, target) -> int:
    """A format written from a material known everywhere (RGL): the input must be a table (MERL, UTIA, RGL)."""
    from ..io.tables import load_table

    try:
        material = load_table(args.input, args.input_format)
    except ValueError as error:
        raise ValueError(
            f"{error}; an {target.title} is written from a table (MERL, UTIA or RGL file), "
            "not from measurements at scattered directions"
        ) from None
    if args.to_rgb:
        material = material.as_rgb()
    target.write_table(material, args.output, overwrite=args.force)
    kind = f"spectral ({len(material.wavelengths)} wavelengths)" if material.wavelengths else "RGB"
    print(f"wrote {args.output}: the {kind} {material.format} table {args.input} as an {target.title}")
    return 0
