"""The export targets: their names, the file suffixes each writes, their options, and the check of an output path.

``check_output`` runs before any work, so that a refit of tens of seconds is
not spent on an export whose file cannot be written.
"""

from __future__ import annotations

from pathlib import Path

TARGETS = ("mitsuba", "gltf", "materialx")
SUFFIXES = {"mitsuba": (".xml", ".json"), "gltf": (".gltf",), "materialx": (".mtlx",)}
DISTRIBUTIONS = ("auto", "beckmann", "ggx")  # mitsuba: the family of refitted lobes
EXTENSIONS = ("auto", "none", "specular")  # gltf: KHR_materials_specular


def check_target(to: str) -> None:
    """Refuse a target not in ``TARGETS``."""
    if to not in TARGETS:
        raise ValueError(f"unknown export target {to!r}; targets: {', '.join(TARGETS)}")


def check_output(to: str, out, overwrite: bool = False, inputs=()) -> Path:
    """Refuse, before any work, an output with the wrong suffix, an existing one (without overwrite), an input."""
    check_target(to)
    out = Path(out)
    if out.suffix.lower() not in SUFFIXES[to]:
        raise ValueError(f"{out}: a {to} export is {' or '.join(SUFFIXES[to])}")
    for other in inputs:
        if Path(other).exists() and out.exists() and out.resolve() == Path(other).resolve():
            raise ValueError(f"{out}: refusing to overwrite the input file")
    if out.exists() and not overwrite:
        raise ValueError(f"{out}: file exists (use --force to replace it)")
    if not out.parent.is_dir() and str(out.parent):
        raise ValueError(f"{out}: directory {out.parent} does not exist")
    return out
