"""Spatially varying BRDFs (SVBRDFs): image stacks in, per-texel parameter maps out, quick-look renders.

The stage after batched fitting for a flat sample photographed under several
lights.  Modules:

* ``_stack.py``: the stack's TOML description, per-texel geometry, images (whole or by rows) as
  ``brdffit.Problems``;
* ``_texels.py``: ``StackTexels``, a stack's texels as problems built a block of rows at a time;
* ``_maps.py``: parameter maps (multi-channel EXR, PNG previews, ``maps.json``);
* ``_render.py``: a fitted BRDF on a sphere, or a parameter map, under a directional light.
"""

from ._maps import MAPS_FILE, MAPS_JSON, read_exr, read_maps, result_planes, write_exr, write_maps, write_previews
from ._render import (
    check_render_output,
    light_direction,
    load_fit,
    render_maps,
    render_sphere,
    render_sphere_grid,
    tone_map,
    write_render,
)
from ._stack import (
    Emitter,
    Stack,
    StackImages,
    load_stack,
    read_image,
    read_stack,
    stack_geometry,
    stack_problems,
    texel_positions,
)
from ._texels import StackTexels

__all__ = [
    "MAPS_FILE",
    "MAPS_JSON",
    "read_exr",
    "read_maps",
    "result_planes",
    "write_exr",
    "write_maps",
    "write_previews",
    "light_direction",
    "load_fit",
    "render_maps",
    "check_render_output",
    "render_sphere",
    "render_sphere_grid",
    "tone_map",
    "write_render",
    "Emitter",
    "Stack",
    "StackImages",
    "StackTexels",
    "load_stack",
    "read_image",
    "read_stack",
    "stack_geometry",
    "stack_problems",
    "texel_positions",
]
