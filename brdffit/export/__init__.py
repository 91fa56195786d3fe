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

# The face only hands names on: the logic is in _export (an export's steps) and _targets (the
# targets, their suffixes and options).  Both import only the standard library at module level,
# so importing them here keeps ``import brdffit.export`` cheap.
from ._export import export, export_maps, load, plan, with_validity, write
from ._targets import DISTRIBUTIONS, EXTENSIONS, SUFFIXES, TARGETS
from ._targets import check_output as check_output  # for ``brdffit export``; outside __all__, as before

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
