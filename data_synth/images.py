"""Synthetic image stacks: a flat sample with known parameter maps, photographed under several lights.

The geometry and the pixel convention are brdffit's (``brdffit.svbrdf``):
a pixel is L = f_r(ωi, ωo) · E · cos θi.  The truth maps are written beside
the images (``truth.exr``, named channels), so a fit of the stack can be
checked texel by texel.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

import brdffit
from brdffit._atomic import atomic_folder
from brdffit.batch import DEFAULT_BLOCK_PROBLEMS  # as many texels at a time as fit-images reads
from brdffit.svbrdf import Emitter, Stack, stack_geometry, write_exr


def default_maps(height: int = 64, width: int = 64, channels: int = 1) -> dict[str, np.ndarray]:
    """Truth maps for a Beckmann/GGX-like model: roughness ramps along x, kd along y, ks in 8-texel checks."""
    x = (np.arange(width) + 0.5) / width
    y = (np.arange(height) + 0.5) / height
    xx, yy = np.meshgrid(x, y)
    checks = ((np.arange(height)[:, None] // 8 + np.arange(width)[None, :] // 8) % 2).astype(float)
    roughness = 0.08 + 0.22 * xx + 0.02 * np.sin(6.0 * yy)
    kd = 0.05 + 0.35 * yy
    ks = 0.4 + 0.4 * checks
    if channels == 1:
        return {"kd": kd, "ks": ks, "roughness": roughness}
    return {
        "kd_r": kd,
        "kd_g": 0.8 * kd,
        "kd_b": 0.5 * kd + 0.02,
        "ks_r": ks,
        "ks_g": ks,
        "ks_b": ks,
        "roughness": roughness,
    }


def default_lights(count: int = 12, max_theta: float = 75.0) -> list[Emitter]:
    """``count`` directional lights, θ from 3° to ``max_theta`` (more near the mirror direction), φ golden-angle."""
    thetas = 3.0 + (max_theta - 3.0) * (np.arange(count) / max(count - 1, 1)) ** 1.5
    phis = np.arange(count) * 137.508
    lights = []
    for theta, phi in zip(np.deg2rad(thetas), np.deg2rad(phis)):
        lights.append(
            Emitter(
                direction=(math.sin(theta) * math.cos(phi), math.sin(theta) * math.sin(phi), math.cos(theta)),
                strength=1.0,
            )
        )
    return lights


DEFAULT_CAMERA = Emitter(position=(0.0, 0.0, 400.0))


def _model_maps(model: brdffit.models.Model, maps: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The model's parameter maps; ``roughness`` fills the lobe's roughness parameter."""
    out = {}
    defaults = model.defaults()
    shape = next(iter(maps.values())).shape
    for name in model.param_names:
        if name in maps:
            out[name] = np.asarray(maps[name], float)
        elif "roughness" in maps and name in ("sigma", "alpha", "m", "alpha_x", "alpha_y"):
            out[name] = np.asarray(maps["roughness"], float)
        else:
            out[name] = np.full(shape, defaults[name])
    for name, plane in out.items():
        spec = model.spec[name]
        if np.any(plane < spec.lower) or np.any(plane > spec.upper):
            raise ValueError(f"truth map {name} leaves its bounds {spec.bounds_text}")
    return out


def _stack_of(lights, camera: Emitter, width: float) -> Stack:
    return Stack(Path("."), width, camera, tuple(Path(f"light_{k:02d}") for k in range(len(lights))), tuple(lights), {})


def _radiance_rows(model, maps, stack: Stack, rows: tuple[int, int], noise, relative_noise: float) -> np.ndarray:
    """(n_lights, end − begin, W, C) float32 radiance of rows [begin, end); ``noise``: the run's Generator."""
    height, width_px = next(iter(maps.values())).shape
    begin, end = rows
    wi, wo, irradiance = stack_geometry(stack, height, width_px, rows)
    flat = {name: plane[begin:end].reshape(-1, 1) for name, plane in maps.items()}
    with jax.enable_x64(True):
        brdf = np.asarray(
            jax.jit(model.brdf)({k: jnp.asarray(v) for k, v in flat.items()}, jnp.asarray(wi), jnp.asarray(wo))
        )
    brdf = brdf.reshape(*wi.shape[:2], model.channels)
    radiance = brdf * (irradiance * np.clip(wi[..., 2], 0.0, None))[..., None]
    if relative_noise:
        # drawn texel by texel in row-major order, so the noise of a texel does not depend on the row blocks
        radiance = radiance * (1.0 + relative_noise * noise.standard_normal(radiance.shape))
    images = np.moveaxis(radiance, 1, 0).reshape(len(stack.lights), end - begin, width_px, model.channels)
    return images.astype(np.float32)


def _row_blocks(height: int, width_px: int, texels: int = DEFAULT_BLOCK_PROBLEMS):
    step = max(1, texels // width_px)
    return [(begin, min(begin + step, height)) for begin in range(0, height, step)]


def render_stack(
    model,
    maps: Mapping[str, np.ndarray],
    lights,
    camera: Emitter = DEFAULT_CAMERA,
    width: float = 64.0,
    relative_noise: float = 0.01,
    seed: int = 0,
):
    """(n_lights, H, W, C) radiance of the sample, and the model's truth maps ({name: (H, W)})."""
    maps = _model_maps(model, maps)
    height, width_px = next(iter(maps.values())).shape
    stack, noise = _stack_of(lights, camera, width), np.random.default_rng(seed)
    blocks = [_radiance_rows(model, maps, stack, rows, noise, relative_noise) for rows in _row_blocks(height, width_px)]
    return np.concatenate(blocks, axis=1), maps


def _vector(values) -> str:
    return "[" + ", ".join(f"{v:.9g}" for v in values) + "]"


def write_stack(
    folder,
    model="beckmann",
    maps: Mapping[str, np.ndarray] | None = None,
    lights=None,
    camera: Emitter = DEFAULT_CAMERA,
    width: float = 64.0,
    relative_noise: float = 0.01,
    seed: int = 0,
    image_format: str = "exr",
    size: int = 64,
    channels: int = 1,
    overwrite: bool = False,
) -> Path:
    """Write a stack folder: images, ``stack.toml`` (with [noise] when noisy) and ``truth.exr``.

    Returns the path of ``stack.toml``.  PNG/TIFF images are scaled by the
    brightest pixel (recorded as the lights' irradiance), so 8/16-bit files
    keep their range.
    """
    if image_format not in ("exr", "hdr", "tif", "png"):
        raise ValueError(f"image format {image_format!r}: use exr, hdr, tif or png")
    model = brdffit.models.get(model, channels=channels) if isinstance(model, str) else model
    maps = default_maps(size, size, model.channels) if maps is None else maps
    lights = default_lights() if lights is None else list(lights)
    truth = _model_maps(model, maps)
    height, width_px = next(iter(truth.values())).shape
    stack = _stack_of(lights, camera, width)
    blocks = _row_blocks(height, width_px)

    def rendered():  # the images a block of rows at a time: memory follows the block, not the stack
        noise = np.random.default_rng(seed)
        for rows in blocks:
            yield rows, _radiance_rows(model, truth, stack, rows, noise, relative_noise)

    scale = 1.0
    if image_format in ("png", "tif"):  # a first pass for the brightest pixel
        scale = max(float(np.max(images)) for _, images in rendered()) * 1.05
    folder = Path(folder)
    with atomic_folder(folder, overwrite=overwrite) as staging:
        lines = [
            f"# synthetic stack: {model.name}, {len(lights)} lights, {relative_noise:g} relative noise, seed {seed}",
            "[sample]",
            f"width = {width:g}",
            "",
            "[camera]",
        ]
        if camera.position is not None:
            lines.append(f"position = {_vector(camera.position)}")
        else:
            lines.append(f"direction = {_vector(camera.direction)}")
        if relative_noise:
            lines += ["", "[noise]", f"relative = {relative_noise:g}", "floor = 1e-6"]
        names = [f"light_{k:02d}.{image_format}" for k in range(len(lights))]
        with _ImageWriters([staging / name for name in names], height, width_px, model.channels, image_format) as out:
            for rows, images in rendered():
                out.write(rows, np.clip(images / scale, 0.0, 1.0) if image_format in ("png", "tif") else images)
        for light, name in zip(lights, names):
            key, vector = (
                ("direction", light.direction) if light.direction is not None else ("position", light.position)
            )
            strength = "irradiance" if light.direction is not None else "intensity"
            lines += [
                "",
                "[[image]]",
                f'file = "{name}"',
                f"light = {{ {key} = {_vector(vector)}, {strength} = {light.strength / scale:.9g} }}",
            ]
        (staging / "stack.toml").write_text("\n".join(lines) + "\n")
        write_exr(staging / "truth.exr", truth)
    return folder / "stack.toml"


class _ImageWriters:
    """One OpenImageIO output per light, written a block of scanlines at a time (top to bottom)."""

    def __init__(self, paths, height: int, width: int, channels: int, image_format: str):
        import OpenImageIO as oiio

        pixel = {"exr": oiio.FLOAT, "hdr": oiio.FLOAT, "tif": oiio.UINT16, "png": oiio.UINT16}[image_format]
        self.repeat = 3 if image_format == "hdr" and channels == 1 else 1  # HDR is RGB only
        self.outputs = []
        for path in paths:
            spec = oiio.ImageSpec(width, height, channels * self.repeat, pixel)
            output = oiio.ImageOutput.create(str(path))
            if output is None or not output.open(str(path), spec):
                self.close()
                raise OSError(f"{path}: cannot write: {oiio.geterror()}")
            self.outputs.append((path, output))

    def write(self, rows: tuple[int, int], images: np.ndarray) -> None:
        if self.repeat > 1:
            images = np.repeat(images, self.repeat, axis=-1)
        for (path, output), image in zip(self.outputs, images):
            if not output.write_scanlines(rows[0], rows[1], 0, np.ascontiguousarray(image, np.float32)):
                raise OSError(f"{path}: cannot write: {output.geterror()}")

    def close(self) -> None:
        for _, output in self.outputs:
            output.close()
        self.outputs = []

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()
