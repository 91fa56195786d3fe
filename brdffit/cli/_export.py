"""``brdffit export``: export a fit (or SVBRDF maps) to Mitsuba 3, glTF 2.0 or MaterialX.

Bad input — an unknown target, a fit JSON that is not one or lacks
parameters, a model with no export path, an existing output without
``--force`` — is a ``ValueError``, which ``main`` turns into one
line ``error: …`` on stderr and exit code 2.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from .._caches import enable_compilation_cache

NAME = "export"
HELP = "export a fit (or SVBRDF maps) to Mitsuba 3, glTF 2.0 or MaterialX"


def add_parser(commands, config_defaults=None) -> None:
    """Register the command on the ``brdffit`` subparsers."""
    from ..export import DISTRIBUTIONS, EXTENSIONS, TARGETS

    export = commands.add_parser(
        NAME,
        help=HELP,
        description="Write a fitted material in a renderer's own terms, with the conversions used and the "
        "expected error (measured over the hemisphere) in the file's metadata and on the terminal. "
        "See docs/export.md.",
    )
    export.add_argument(
        "input",
        help="fit JSON (brdffit fit --json), a posterior report folder (brdffit posterior --report: the median, "
        "with intervals of the renderer's values), or an SVBRDF maps folder (maps.json + params.exr; --to gltf only)",
    )
    export.add_argument("--to", required=True, choices=TARGETS, help="renderer: mitsuba, gltf or materialx")
    export.add_argument(
        "--out",
        required=True,
        help="output: .xml or .json (mitsuba), .gltf (gltf), .mtlx (materialx); for maps a folder "
        "or FILE.gltf with textures beside it",
    )
    export.add_argument("--model", help="which fit of a comparison JSON (default: the best-ranked)")
    export.add_argument(
        "--distribution",
        choices=DISTRIBUTIONS,
        default="auto",
        help="mitsuba: microfacet family for refitted lobes (default auto: Beckmann-like lobes to "
        "beckmann, GGX to ggx)",
    )
    export.add_argument(
        "--extensions",
        choices=EXTENSIONS,
        default="auto",
        help="gltf: KHR_materials_specular use (default auto: when it lowers the error by 5 %% or more)",
    )
    export.add_argument(
        "--collapse",
        action="store_true",
        help="gltf: refit a mixture into glTF's single specular lobe (refused otherwise)",
    )
    export.add_argument(
        "--verify",
        action="store_true",
        help="mitsuba: evaluate the exported BSDF with Mitsuba 3 itself and report its error too",
    )
    export.add_argument(
        "--draws",
        type=int,
        default=0,
        help="posterior folder: also write this many posterior draws as variants (OUT_draw01.xml …)",
    )
    export.add_argument(
        "--interval-draws",
        type=int,
        default=200,
        help="posterior folder: draws behind the intervals in the metadata (default 200)",
    )
    export.add_argument("--seed", type=int, default=0, help="posterior folder: which draws (default 0)")
    export.add_argument("--name", help="material name in the file (default: the input's name)")
    export.add_argument("--force", action="store_true", help="replace existing output files")
    export.add_argument("--quiet", action="store_true", help="print nothing on success")
    export.set_defaults(run=run)


def _target_options(args) -> dict:
    """The options of ``--to``'s exporter (``brdffit.export.plan``)."""
    return {
        "mitsuba": {"distribution": args.distribution},
        "gltf": {"extensions": args.extensions, "collapse": args.collapse},
    }.get(args.to, {})


def _say(args, text: str) -> None:
    if not args.quiet:
        print(text)


def run(args) -> int:
    source = Path(args.input)
    posterior_files = source.is_dir() and any((source / n).exists() for n in ("chain.npz", "summary.json"))
    if posterior_files and not (source / "maps.json").exists():
        return _run_posterior(args, source)
    if args.draws:
        raise ValueError("--draws applies to a posterior report folder (brdffit posterior --report DIR)")
    if source.is_dir():
        return _run_maps(args, source)
    from ..export import check_output, plan, with_validity, write

    if args.to != "mitsuba" and args.verify:
        raise ValueError("--verify applies to --to mitsuba only")
    if args.to != "gltf" and args.collapse:
        raise ValueError("--collapse applies to --to gltf only")
    out = check_output(args.to, args.out, args.force, [source])
    from ..export.common import read_fit

    material = read_fit(source, args.model)
    if args.name:
        material = dataclasses.replace(material, name=args.name)
    enable_compilation_cache()
    options = _target_options(args)
    result = with_validity(plan(material, args.to, **options))
    if args.verify:
        from ..export.mitsuba import verify

        measured = verify(result)
        result = dataclasses.replace(result, extra=dict(result.extra, mitsuba_verification=measured))
    write(result, out, overwrite=args.force, protect=[source])
    if not args.quiet:
        print(result.summary())
        if material.converged is False:
            print("  note: the fit itself did not converge (statistics.converged = false)")
        if args.verify:
            m = result.extra["mitsuba_verification"]
            print(
                f"  Mitsuba 3 evaluation vs the fit: {100 * m['rel_rms']:.3g} % (cosine-weighted L2); over the lobe "
                f"max {100 * m['max_rel_lobe']:.3g} %, rms {100 * m['rms_rel_lobe']:.3g} %"
            )
        print(f"wrote {out}")
    return 0


def _run_maps(args, folder: Path) -> int:
    if args.to != "gltf":
        raise ValueError(f"{folder}: SVBRDF maps export to --to gltf only (a texture set), not {args.to}")
    if args.verify or args.collapse or args.model:
        raise ValueError("--verify, --collapse and --model do not apply to SVBRDF maps")
    from ..export.maps import export_maps, read_maps, summary_text

    maps = read_maps(folder)
    out = Path(args.out)
    if out.suffix and out.suffix.lower() != ".gltf":
        raise ValueError(f"{out}: a texture-set export is a folder or FILE.gltf")
    enable_compilation_cache()
    summary = export_maps(maps, out, overwrite=args.force, name=args.name)
    if not args.quiet:
        print(summary_text(summary, out))
    return 0


def _run_posterior(args, folder: Path) -> int:
    """A posterior report folder: the median material with the renderer values' intervals, and draws."""
    from ..export.posterior import export_posterior, variant_paths

    if args.verify or args.model:
        raise ValueError("--verify and --model do not apply to a posterior folder")
    if args.to != "gltf" and args.collapse:
        raise ValueError("--collapse applies to --to gltf only")
    if not 0 <= args.draws <= 1000:
        raise ValueError(f"--draws {args.draws}: give 0 to 1000 draws")
    if not 1 <= args.interval_draws <= 100_000:
        raise ValueError(f"--interval-draws {args.interval_draws}: give at least one draw")
    enable_compilation_cache()
    options = _target_options(args)
    say = None if args.quiet else print
    median, variants = export_posterior(
        folder,
        args.to,
        args.out,
        draws=args.draws,
        interval_draws=args.interval_draws,
        seed=args.seed,
        name=args.name,
        overwrite=args.force,
        progress=say,
        **options,
    )
    if not args.quiet:
        print(median.summary())
        posterior = median.extra["posterior"]
        print(f"  posterior intervals of the renderer's values ({posterior['method']}):")
        for key, q in posterior["intervals"].items():
            print(
                f"    {key:<28}{q['exported']:>12.5g}   68 %: [{q['q16']:.5g}, {q['q84']:.5g}]"
                f"   95 %: [{q['q2.5']:.5g}, {q['q97.5']:.5g}]"
            )
        print(f"wrote {args.out}")
        for path in variant_paths(args.out, len(variants)):
            print(f"wrote {path}")
    return 0
