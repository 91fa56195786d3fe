"""Export fitted materials to renderers — Mitsuba 3, glTF 2.0, MaterialX — with the expected error.

A fit is useful once a renderer reproduces it.  Each exporter writes the
renderer's own parameters and says, in the file's metadata and in
``ExportResult.summary``, which conversions it used (see
``brdffit.conventions``), whether they are exact, and how far the
exported material is from the fitted BRDF — measured over the hemisphere
(``brdffit.export.refit``), not assumed:

* ``mitsuba``: ``diffuse`` + ``roughconductor`` (``material = none``) in
  nested ``blendbsdf`` plugins whose weights and reflectances reproduce the sum
  kd/π + ks·S exactly; Beckmann, GGX and anisotropic GGX fits are copied,
  others refitted (``brdffit.export.mitsuba``);
* ``gltf``: a metallic-roughness material, with KHR_materials_specular and
  KHR_materials_anisotropy where they help; exact for GGX fits through
  KHR_materials_specular, refitted otherwise (``brdffit.export.gltf``);
  SVBRDF parameter maps become a texture set (``brdffit.export.maps``);
* ``materialx``: an ``add`` of ``oren_nayar_diffuse_bsdf`` and
  ``generalized_schlick_bsdf`` nodes (``brdffit.export.materialx``).

``export("fit.json", "mitsuba", "material.xml")`` writes the file and returns the
result, whose ``summary()`` gives the conversions and the expected error.

The submodules are imported when used: ``import brdffit.export`` is cheap.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

TARGETS = ("mitsuba", "gltf", "materialx")
SUFFIXES = {"mitsuba": (".xml", ".json"), "gltf": (".gltf",), "materialx": (".mtlx",)}
DISTRIBUTIONS = ("auto", "beckmann", "ggx")  # mitsuba: the family of refitted lobes
EXTENSIONS = ("auto", "none", "specular")  # gltf: KHR_materials_specular

__all__ = [
    "DISTRIBUTIONS",
    "EXTENSIONS",
    "SUFFIXES",
    "TARGETS",
    "export",
    "export_maps",
    "load",
    "plan",
    "with_validity",
    "write",
]


def load(fit: Any, model: str | None = None):
    """A ``brdffit.export.common.FittedMaterial`` from a fit JSON path, its dict, or a FitResult."""
    from .common import FittedMaterial, from_dict, read_fit

    if isinstance(fit, FittedMaterial):
        return fit
    if isinstance(fit, (str, Path)):
        return read_fit(fit, model)
    if isinstance(fit, Mapping):
        return from_dict(fit, model=model)
    if hasattr(fit, "to_dict"):
        return from_dict(fit.to_dict(), model=model)
    raise TypeError(f"cannot export {type(fit).__name__}: give a fit JSON path, its dict or a FitResult")


def _check_target(to: str) -> None:
    if to not in TARGETS:
        raise ValueError(f"unknown export target {to!r}; targets: {', '.join(TARGETS)}")


def check_output(to: str, out, overwrite: bool = False, inputs=()) -> Path:
    """Refuse, before any work, an output with the wrong suffix, an existing one (without overwrite), an input."""
    _check_target(to)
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


def plan(fit: Any, to: str, **options):
    """The export of ``fit`` to ``to`` without writing: an ``brdffit.export.common.ExportResult``.

    Options: ``distribution`` (mitsuba: ``auto``, ``beckmann``, ``ggx``),
    ``extensions`` (gltf: ``auto``, ``none``, ``specular``), ``collapse``
    (gltf: refit one lobe to a mixture), ``model`` (which fit of a comparison JSON).
    """
    _check_target(to)
    material = load(fit, options.pop("model", None))
    if to == "mitsuba":
        from .mitsuba import plan as target_plan
    elif to == "gltf":
        from .gltf import plan as target_plan
    else:
        from .materialx import plan as target_plan
    return target_plan(material, **options)


def with_validity(result):
    """``result`` with the fitted material's physical validity (``brdffit.report.validity``) in its metadata."""
    import dataclasses

    from ..report.validity import physical_validity

    validity = physical_validity(result.material.model, result.material.params)
    return dataclasses.replace(result, extra={**result.extra, "validity": validity})


def write(result, out, overwrite: bool = False, protect=()) -> Path:
    """Write an ``brdffit.export.common.ExportResult`` to ``out`` (atomically)."""
    if result.target == "mitsuba":
        from .mitsuba import write as target_write
    elif result.target == "gltf":
        from .gltf import write as target_write
    else:
        from .materialx import write as target_write
    return target_write(result, out, overwrite=overwrite, protect=protect)


def export(fit: Any, to: str, out, *, overwrite: bool = False, **options):
    """Plan and write: ``export("fit.json", "gltf", "material.gltf")``; returns the ExportResult."""
    inputs = [fit] if isinstance(fit, (str, Path)) else []
    check_output(to, out, overwrite, inputs)
    result = with_validity(plan(fit, to, **options))
    write(result, out, overwrite=overwrite, protect=inputs)
    return result


def export_maps(folder, out, *, overwrite: bool = False, name: str | None = None) -> dict:
    """An SVBRDF maps folder (maps.json + params.exr) → a glTF texture set; returns the summary."""
    from .maps import export_maps as write_maps
    from .maps import read_maps

    return write_maps(read_maps(folder), out, overwrite=overwrite, name=name)
