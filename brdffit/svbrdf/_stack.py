"""Image stacks of a flat sample: per-texel geometry and OpenImageIO input, as batched fitting problems.

A *stack* is a set of images of one flat sample, each under its own light,
described by a TOML file (``brdffit synth-images`` writes one):

    [sample]
    width = 64.0                  # sample extent along x (mm; any unit, used consistently)
    [camera]                      # directional: direction = [x, y, z] towards the camera
    position = [0.0, 0.0, 250.0]  # or a point camera
    [noise]                       # optional: stderr = relative·value + floor  (enables χ²)
    relative = 0.01
    [[image]]
    file = "light_00.exr"         # relative to the TOML file
    light = { direction = [0.3, 0.0, 0.95], irradiance = 1.0 }
    # or light = { position = [x, y, z], intensity = I }  (a point light: E = I / d²)

The sample lies in z = 0, centred on the origin, x to the right and y up
(image rows run down).  Texel (row r, column c) is at
x = ((c + ½)/W − ½)·width, y = (½ − (r + ½)/H)·height with height = width·H/W.
A pixel holds the radiance L = f_r(ωi, ωo) · E · cos θi, with E the
irradiance normal to the light (``irradiance``, or ``intensity``/d² for a point
light), so the BRDF sample is f_r = L / (E cos θi).  Texels a light does not
reach (below their horizon) carry no weight; a light below the whole sample is
an error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..batch import Problems, problems_from_arrays


@dataclass(frozen=True)
class Emitter:
    """A light or camera: a direction (towards it, at infinity) or a position, and its strength."""

    direction: tuple[float, float, float] | None = None
    position: tuple[float, float, float] | None = None
    strength: float = 1.0  # irradiance E (directional) or intensity I (point: E = I / d²)

    def towards(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Unit vectors from ``points`` (…, 3) to the emitter, and the irradiance there (…)."""
        if self.direction is not None:
            d = np.asarray(self.direction, float)
            d = d / np.linalg.norm(d)
            return np.broadcast_to(d, points.shape).copy(), np.full(points.shape[:-1], self.strength)
        offset = np.asarray(self.position, float) - points
        distance = np.linalg.norm(offset, axis=-1, keepdims=True)
        return offset / distance, self.strength / distance[..., 0] ** 2


@dataclass(frozen=True)
class Stack:
    """A parsed stack description (the images are read by ``read_stack``)."""

    path: Path
    width: float
    camera: Emitter
    files: tuple[Path, ...]
    lights: tuple[Emitter, ...]
    noise: dict[str, float]


def _number(value: Any, where: str) -> float:
    """A finite TOML number (not a boolean), or a ``ValueError`` saying where."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{where} must be a finite number, not {value!r}")
    return float(value)


def _table(value: Any, where: str) -> dict:
    if not isinstance(value, dict):
        raise ValueError(f"{where} must be a table, not {value!r}")
    return value


def _emitter(table: Any, where: str, strength_keys: tuple[str, str]) -> Emitter:
    if not isinstance(table, dict):
        raise ValueError(f"{where} must be a table with direction = [x, y, z] or position = [x, y, z]")
    unknown = set(table) - {"direction", "position", *strength_keys}
    if unknown:
        raise ValueError(f"{where}: unknown key(s) {', '.join(sorted(unknown))}")
    if ("direction" in table) == ("position" in table):
        raise ValueError(f"{where}: give exactly one of direction = [x, y, z] (directional) or position = [x, y, z]")
    key = "direction" if "direction" in table else "position"
    vector = table[key]
    if not (isinstance(vector, list) and len(vector) == 3):
        raise ValueError(f"{where}: {key} must be three numbers, not {vector!r}")
    vector = [_number(v, f"{where}: {key}") for v in vector]
    if key == "direction" and np.linalg.norm(vector) == 0:
        raise ValueError(f"{where}: {key} must not be zero")
    strength_key = strength_keys[0] if key == "direction" else strength_keys[1]
    strength = _number(table.get(strength_key, 1.0), f"{where}: {strength_key}")
    if not strength > 0:
        raise ValueError(f"{where}: the light's strength must be > 0")
    vector = tuple(float(v) for v in vector)
    return (
        Emitter(direction=vector, strength=strength)
        if key == "direction"
        else Emitter(position=vector, strength=strength)
    )


def load_stack(path) -> Stack:
    """Parse a stack TOML (no images read yet); errors name the file and the entry."""
    from ..io.toml import load_toml

    path = Path(path)
    config = load_toml(path, "stack")
    unknown = set(config) - {"sample", "camera", "image", "noise"}
    if unknown:
        raise ValueError(
            f"{path}: unknown table(s) {', '.join(sorted(unknown))}; expected sample, camera, image, noise"
        )
    sample = _table(config.get("sample", {}), f"{path}: [sample]")
    width = _number(sample.get("width", 1.0), f"{path}: [sample] width")
    if not width > 0:
        raise ValueError(f"{path}: [sample] width must be > 0")
    if "camera" not in config:
        raise ValueError(f"{path}: no [camera] table")
    camera = _emitter(config["camera"], f"{path}: [camera]", ("irradiance", "intensity"))
    images = config.get("image", [])
    if not isinstance(images, list) or len(images) < 2:
        raise ValueError(f"{path}: need at least two [[image]] entries (one per light)")
    files, lights = [], []
    for k, entry in enumerate(images):
        where = f"{path}: image {k + 1}"
        if not isinstance(entry, dict) or "file" not in entry or "light" not in entry:
            raise ValueError(f'{where}: needs file = "..." and light = {{...}}')
        if not isinstance(entry["file"], str) or not entry["file"]:
            raise ValueError(f"{where}: file must be a file name, not {entry['file']!r}")
        files.append((path.parent / entry["file"]).resolve())
        lights.append(_emitter(entry["light"], f"{where} light", ("irradiance", "intensity")))
    noise = {
        k: _number(v, f"{path}: [noise] {k}") for k, v in _table(config.get("noise", {}), f"{path}: [noise]").items()
    }
    bad = set(noise) - {"relative", "floor"}
    if bad:
        raise ValueError(f"{path}: [noise] knows relative and floor, not {', '.join(sorted(bad))}")
    return Stack(path, width, camera, tuple(files), tuple(lights), noise)


def texel_positions(height: int, width_px: int, width: float) -> np.ndarray:
    """(H, W, 3) texel centres on the sample plane z = 0 (see the module docstring)."""
    extent_y = width * height / width_px
    x = ((np.arange(width_px) + 0.5) / width_px - 0.5) * width
    y = (0.5 - (np.arange(height) + 0.5) / height) * extent_y
    xx, yy = np.meshgrid(x, y)
    return np.stack([xx, yy, np.zeros_like(xx)], axis=-1)


def read_image(path) -> np.ndarray:
    """An image as float32 (H, W, C) through OpenImageIO; a clear error if it cannot be read."""
    import OpenImageIO as oiio

    path = Path(path)
    if not path.exists():
        raise ValueError(f"{path}: no such image")
    source = oiio.ImageInput.open(str(path))
    if source is None:
        raise ValueError(f"{path}: cannot read the image: {oiio.geterror().strip() or 'unknown format'}")
    try:
        pixels = source.read_image(oiio.FLOAT)
    finally:
        source.close()
    if pixels is None:
        raise ValueError(f"{path}: cannot read the pixels: {oiio.geterror().strip()}")
    pixels = np.asarray(pixels, np.float32)
    return pixels[..., None] if pixels.ndim == 2 else pixels


def read_stack(stack: Stack) -> tuple[np.ndarray, int]:
    """(n_images, H, W, C) radiance, C = 1 or 3 (an alpha channel is dropped); checks sizes and channels."""
    images, shape = [], None
    for file in stack.files:
        pixels = read_image(file)
        channels = pixels.shape[-1]
        if channels == 4 or channels == 2:  # RGBA / YA: drop alpha
            pixels = pixels[..., : channels - 1]
        if pixels.shape[-1] not in (1, 3):
            raise ValueError(f"{file}: {channels} channels; brdffit fits 1 (grey) or 3 (RGB)")
        if shape is None:
            shape = pixels.shape
        elif pixels.shape != shape:
            raise ValueError(
                f"{file}: {pixels.shape[1]}×{pixels.shape[0]} with {pixels.shape[2]} channel(s), but "
                f"{stack.files[0].name} is {shape[1]}×{shape[0]} with {shape[2]}: all images of a "
                "stack need the same size and channels"
            )
        images.append(pixels)
    return np.stack(images), shape[-1]


def stack_geometry(stack: Stack, height: int, width_px: int):
    """Per texel and image: ωi, ωo (H·W, n, 3) and the irradiance E (H·W, n)."""
    points = texel_positions(height, width_px, stack.width).reshape(-1, 3)
    wo, _ = stack.camera.towards(points)
    if np.any(wo[:, 2] <= 0):
        raise ValueError(f"{stack.path}: the camera is below the sample's horizon at some texels")
    wi, irradiance = [], []
    for k, light in enumerate(stack.lights):
        direction, e = light.towards(points)
        if np.all(direction[:, 2] <= 0):
            raise ValueError(
                f"{stack.path}: image {k + 1} ({stack.files[k].name}): the light is below the sample's horizon"
            )
        wi.append(direction)
        irradiance.append(e)
    wi = np.stack(wi, axis=1)
    return wi, np.broadcast_to(wo[:, None, :], wi.shape).copy(), np.stack(irradiance, axis=1)


def stack_problems(stack: Stack, images: np.ndarray, loss: str | None = None) -> Problems:
    """One least-squares problem per texel: its BRDF samples f = L / (E cos θi) under every light."""
    n_images, height, width_px, channels = images.shape
    wi, wo, irradiance = stack_geometry(stack, height, width_px)
    radiance = np.moveaxis(images.reshape(n_images, height * width_px, channels), 0, 1).astype(float)
    cos_i = wi[..., 2]
    lit = cos_i > 1e-6
    brdf = radiance / np.where(lit, irradiance * cos_i, 1.0)[..., None]
    weight = (lit & np.all(np.isfinite(radiance), axis=-1)).astype(float)
    stderr = None
    if stack.noise:
        relative, floor = stack.noise.get("relative", 0.0), stack.noise.get("floor", 0.0)
        scale = np.where(lit, irradiance * cos_i, 1.0)[..., None]
        stderr = (relative * np.abs(radiance) + floor) / scale
        if not np.all(stderr[weight > 0] > 0):
            raise ValueError(f"{stack.path}: [noise] gives a zero stderr for some pixels; add floor = ... > 0")
    return problems_from_arrays(wi, wo, brdf, stderr=stderr, weight=weight, loss=loss)
