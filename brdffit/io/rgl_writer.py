"""Write any isotropic material as an RGL ``.bsdf`` tensor file (Dupuy & Jakob 2018).

An RGL file holds, besides the reflectance table, the microfacet NDF D and
projected area σ that shape its parameterisation (``brdffit/io/rgl.py``):

    f_r(ωi, ωo) cos θo = R(s; θi) · D(ωm) / (4 σ(ωi)),

with s the point of the sample square that the file's VNDF warp maps to ωm.
A material given only as a BRDF has no D, so this writer estimates one from
the material's retro-reflection, as the RGL acquisition does (Dupuy & Jakob
2018, §4; Dupuy et al. 2015, "Extracting microfacet-based BRDF parameters
from arbitrary materials with power iterations"): with G2(ω, ω) ≈ G1(ω) =
cos θ / σ(ω) the back-scattered BRDF is f_r(ω, ω) ∝ D(ω) / (cos θ σ(ω)), and
σ(ω) = ∫ D(ωm) ⟨ω, ωm⟩₊ dωm is linear in D, so D is the positive eigenvector of

    D(ω) ← f_r(ω, ω) cos θ ∫ D(ωm) ⟨ω, ωm⟩₊ dωm,   ∫ D cos θm dωm = 1,

found by power iteration.  The φ integral of ⟨ω, ωm⟩₊ has a closed form, the
θ integral is the trapezoid rule on the file's own θ nodes (θ = u²π/2).

D only decides where the file's samples fall; the reflectance table R is
then the material itself at each sample, R = 4 σ(ωi) f_r cos θo / D(ωm), with
D and σ interpolated exactly as the reader (and Mitsuba 3) interpolates them,
so the file is exact at its nodes whatever the estimate of D.

The material is taken as isotropic: it is sampled at φi = 0 and the file
rotates it about the normal.  It is any callable ``brdf(wi, wo)`` of unit
vectors (n, 3) returning f_r (n, channels), or a table with ``lookup``
(``MerlTable``, ``UtiaTable``, ``RglTable``) or a ``TabulatedMaterial``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .._angles import unit_vectors
from .._channels import checked_wavelengths
from .rgl import Marginal2D, phi_to_u, theta_to_u, u_to_phi, u_to_theta, write_tensor_file

POWER_ITERATIONS = 200
_PHI_STEPS = 16  # azimuths at which the retro-reflection is averaged (the material is taken as isotropic)


def _as_brdf(material) -> Callable:
    table = getattr(material, "table", material)  # a TabulatedMaterial holds its table
    if hasattr(table, "lookup"):
        return lambda wi, wo: np.asarray(table.lookup(wi, wo), np.float64)
    if callable(material):
        return lambda wi, wo: np.asarray(material(wi, wo), np.float64)
    raise TypeError(f"cannot write {type(material).__name__} as RGL: give brdf(wi, wo), a table or a material")


def _channels(values: np.ndarray) -> np.ndarray:
    return values.reshape(len(values), -1)


def projected_cosine(theta, theta_m):
    """∫₀^2π ⟨ω, ωm⟩₊ dφm for ω at θ and ωm at θm: a = cos θ cos θm, b = sin θ sin θm,

    2π max(a, 0) when b ≤ |a|, else 2 (a φ0 + b sin φ0) with cos φ0 = −a/b.
    """
    theta, theta_m = np.broadcast_arrays(np.asarray(theta, float), np.asarray(theta_m, float))
    a = np.cos(theta) * np.cos(theta_m)
    b = np.sin(theta) * np.sin(theta_m)
    with np.errstate(divide="ignore", invalid="ignore"):
        phi0 = np.arccos(np.clip(-a / np.where(b > 0, b, 1.0), -1.0, 1.0))
    partial = 2.0 * (a * phi0 + b * np.sin(phi0))
    return np.where(b <= np.abs(a), 2.0 * np.pi * np.maximum(a, 0.0), partial)


def _theta_weights(u: np.ndarray) -> np.ndarray:
    """Trapezoid weights in u for ∫ g(θ) sin θ dθ over θ = u²π/2 (dθ = π u du)."""
    du = np.diff(u)
    trapezoid = np.zeros_like(u)
    trapezoid[:-1] += 0.5 * du
    trapezoid[1:] += 0.5 * du
    return trapezoid * np.pi * u * np.sin(u_to_theta(u))


def ndf_from_retroreflection(brdf, theta: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(D, σ) at the nodes θ = u²π/2 of an isotropic material, by power iteration (module docstring)."""
    weights = _theta_weights(u)
    kernel = projected_cosine(theta[:, None], theta[None, :]) * weights[None, :]  # σ = kernel @ D
    retro = np.zeros(len(theta))
    for k, t in enumerate(theta):
        phi = np.linspace(0.0, 2.0 * np.pi, _PHI_STEPS, endpoint=False)
        w = unit_vectors(np.full(_PHI_STEPS, t), phi)
        retro[k] = np.nanmean(_channels(brdf(w, w)).mean(axis=1)) if w[0, 2] > 1e-6 else np.nan
    retro = np.nan_to_num(retro, nan=0.0)
    retro[-1] = retro[-2] if retro[-1] <= 0 else retro[-1]  # grazing: no value at 90°, use its neighbour's
    retro = np.maximum(retro, 1e-9 * max(retro.max(), 1e-300))
    d = np.ones(len(theta))
    for _ in range(POWER_ITERATIONS):
        new = retro * np.cos(theta) * (kernel @ d)
        new[-1] = new[-2]  # cos 90° = 0: D at the horizon continues its neighbour
        new /= 2.0 * np.pi * np.sum(new * np.cos(theta) * weights)
        if np.max(np.abs(new - d)) <= 1e-12 * np.max(new):
            d = new
            break
        d = new
    return d, kernel @ d


def rgl_fields(
    material,
    *,
    wavelengths=None,
    theta_i=None,
    ndf_size: int = 64,
    vndf_size: tuple[int, int] = (64, 64),
    table_size: int = 32,
    description: str = "written by brdffit.io.rgl_writer",
) -> dict[str, np.ndarray]:
    """The fields of an isotropic RGL file of ``material`` (module docstring).

    ``wavelengths`` (nm) make a spectral file of the material's channels, else
    it must have 3 (RGB).  ``theta_i`` (radians) are the tabulated incidences,
    by default 9 from 0 to 88.2°.
    """
    brdf = _as_brdf(material)
    wavelengths = getattr(material, "wavelengths", None) if wavelengths is None else wavelengths
    theta_i = np.linspace(0.0, 0.98 * np.pi / 2, 9) if theta_i is None else np.asarray(theta_i, float)
    if theta_i.ndim != 1 or theta_i.size < 2 or np.any(np.diff(theta_i) <= 0) or theta_i[-1] >= np.pi / 2:
        raise ValueError("theta_i must be at least two increasing incidences below 90° (radians)")
    phi_i = np.zeros(1)
    u = np.linspace(0.0, 1.0, ndf_size)
    theta = u_to_theta(u)
    d, sigma = ndf_from_retroreflection(brdf, theta, u)
    ndf_field = np.tile(d, (2, 1))
    sigma_field = np.tile(sigma, (2, 1))
    ndf_warp = Marginal2D(ndf_field, normalize=False, sampling=False)
    sigma_warp = Marginal2D(sigma_field, normalize=False, sampling=False)
    weights = _theta_weights(u)
    height, width = vndf_size
    vy, vx = np.meshgrid(np.linspace(0, 1, height), np.linspace(0, 1, width), indexing="ij")
    m_grid = unit_vectors(u_to_theta(vx), u_to_phi(vy))
    d_grid = ndf_warp.eval(np.stack([vx.ravel(), vy.ravel()], axis=-1)).reshape(vx.shape)
    vndf = np.zeros((1, len(theta_i), height, width))
    for b, t in enumerate(theta_i):
        wi = unit_vectors(np.array(t), np.array(0.0))
        sigma_i = float(projected_cosine(t, theta) @ (weights * d))
        vndf[0, b] = np.maximum(m_grid @ wi, 0.0) * d_grid / sigma_i * 2.0 * np.pi**2 * vx * np.sin(u_to_theta(vx))
    warp = Marginal2D(vndf.astype(np.float32), (phi_i.astype(np.float32), theta_i.astype(np.float32)))
    nodes = np.linspace(0, 1, table_size)
    sy, sx = np.meshgrid(nodes, nodes, indexing="ij")
    s = np.stack([sx.ravel(), sy.ravel()], axis=-1)
    tables = []
    for t in theta_i:
        u_m = warp.sample(s, (np.zeros(len(s)), np.full(len(s), t)))
        m = unit_vectors(u_to_theta(u_m[:, 0]), u_to_phi(u_m[:, 1]))
        wi = np.broadcast_to(unit_vectors(np.array(t), np.array(0.0)), m.shape)
        wo = 2.0 * np.sum(m * wi, axis=1, keepdims=True) * m - wi
        above = wo[:, 2] > 1e-9
        f = np.zeros((len(s), 1))
        if above.any():
            f = np.zeros((len(s), _channels(brdf(wi[above][:1], wo[above][:1])).shape[1]))
            f[above] = np.nan_to_num(_channels(brdf(np.ascontiguousarray(wi[above]), wo[above])), nan=0.0)
        u_wi = np.array([[theta_to_u(t), phi_to_u(0.0)]])  # where the reader looks σ(ωi) up
        scale = 4.0 * sigma_warp.eval(u_wi)[0] / np.maximum(ndf_warp.eval(u_m), 1e-300)
        r = f * (np.clip(wo[:, 2], 0.0, None) * scale)[:, None]
        tables.append(r.T.reshape(-1, table_size, table_size))
    table = np.stack(tables)[None]  # (φi, θi, channels, H, W)
    channels = table.shape[2]
    fields = {
        "description": description,
        "jacobian": np.array([1], np.uint8),
        "theta_i": theta_i.astype(np.float32),
        "phi_i": phi_i.astype(np.float32),
        "ndf": ndf_field.astype(np.float32),
        "sigma": sigma_field.astype(np.float32),
        "vndf": vndf.astype(np.float32),
        "luminance": (table.mean(axis=2) + 1e-3 * max(float(table.max()), 1e-300)).astype(np.float32),
    }
    if wavelengths is not None and len(wavelengths):
        wavelengths = checked_wavelengths(wavelengths)
        if len(wavelengths) != channels:
            raise ValueError(f"{len(wavelengths)} wavelengths for a material of {channels} channel(s)")
        fields["wavelengths"] = np.asarray(wavelengths, np.float32)
        fields["spectra"] = table.astype(np.float32)
    else:
        if channels != 3:
            raise ValueError(f"an RGB RGL file needs a material of 3 channels, not {channels} (or give wavelengths)")
        fields["rgb"] = table.astype(np.float32)
    return fields


def write_rgl(material, path, *, overwrite: bool = False, protect=(), **settings):
    """Write ``rgl_fields(material, **settings)`` as an RGL ``.bsdf`` file, atomically; the path.

    An existing file is replaced only with ``overwrite``; ``protect`` lists
    input files that must never be the target.
    """
    source = getattr(material, "source", None)
    protect = (*protect, source) if isinstance(source, str) else tuple(protect)
    return write_tensor_file(path, rgl_fields(material, **settings), overwrite=overwrite, protect=protect)
