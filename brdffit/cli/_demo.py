"""``brdffit demo``: the main job on built-in defaults."""

from __future__ import annotations

import sys
from pathlib import Path

NAME = "demo"
HELP = "synthesize a two-lobe material, fit every model, write a report"


def add_parser(commands, config_defaults=None) -> None:
    """Register the command on the ``brdffit`` subparsers (``config_defaults``: from ``--config``)."""
    demo = commands.add_parser(
        NAME,
        help=HELP,
        description="The main job on built-in defaults (see the README).",
    )
    demo.add_argument("--out", default="brdffit-demo", help="report folder (default brdffit-demo)")
    demo.add_argument("--seed", type=int, default=0, help="noise seed (default 0)")
    demo.add_argument("--force", action="store_true", help="replace an existing report folder")
    demo.add_argument("--quiet", action="store_true", help="print nothing on success")
    demo.set_defaults(run=run)


def run(args) -> int:
    from ..demo import run_demo

    say = (lambda line: None) if args.quiet else print
    comparison, elapsed = run_demo(
        Path(args.out), seed=args.seed, force=args.force, say=say, progress=not args.quiet and sys.stderr.isatty()
    )
    if not args.quiet:
        print(f"\n{comparison.table()}\n")
        print(f"best model: {comparison.best.model.name}\n{comparison.best.report()}\n")
        print(
            f"wrote {Path(args.out)}/ (report.txt, ranking.json, fit_*.json, slices_*.png, measurements.csv, "
            f"posterior/report.html) in {elapsed:.1f} s"
        )
    return 0
