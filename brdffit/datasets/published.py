"""Published per-material fits of the MERL materials, parsed and converted to brdffit's conventions.

Shipped in ``data/published_fits/`` (copied unchanged):

* ``ngan_*.fit``: Ngan, Durand & Matusik 2005, "Experimental Analysis of BRDF
  Models" (86 materials, Lambertian + one lobe, Ngan's cosine-weighted L2);
* ``low_*.fit``: Löw, Kronander, Ynnerman & Unger 2012, "BRDF models for
  accurate and efficient rendering of glossy surfaces" (100 materials, E1 and
  E2 metrics); ``bagher_sgd.fit``: Bagher et al. 2012 (shifted gamma).
  These come from bsdfbenchmark/bbm ``fits/`` (``LICENSE.bbm``).
* ``abc_merl_params.csv`` (Löw 2012 ABC) and ``sgd_merl_params.csv`` (Bagher
  2012, with per-channel fit error): tables from jdupuy/dj_brdf ``dj_brdf.h``
  (public domain); :func:`read_csv_table`, :func:`csv_rows_by_material`,
  :func:`evaluate_csv_row`.

Each ``.fit`` line is ``name = Aggregate(Lambertian(albedo = [r, g, b]),
Model(param = value | [r, g, b] | [[…], […]], …))``; :func:`read_table`
returns :class:`PublishedFit` records.  Each model is defined in bbm's
``include/bsdfmodel/`` headers; the ones brdffit can represent are
converted by :func:`to_brdffit` (kd is the Lambertian albedo in both):

=================  ==========================================================  ====================================
bbm model          bbm definition (× albedo)                                   brdffit
=================  ==========================================================  ====================================
NganCookTorrance   D_B(h; m) G_V F_Schlick(f0 = eta) / (π (N·L)(N·V)),         cook_torrance, σ = m, f0 = eta,
                   D_B normalised (1/π), ``ngan.h``, ``microfacet.h``          ks = albedo · 4/π  (exact)
NganWard           exp(−tan²θh/α²) / (4π α² √((N·L)(N·V))), ``ward.h``        ward, αx = αy = α, ks = albedo (exact)
NganBlinnPhong     bbm: alias of mirror Phong (n+2)/(2π) (R·V)^n, ``phong.h``   blinn_phong, n = sharpness,
                   read here as (n+2)/(2π) (N·H)^n (see below)                  ks = 4 · albedo
LowCookTorrance    D_B,unnormalised G_V F_Cook(η) / (π (N·L)(N·V)),            cook_torrance, σ = m, ks = 4 · albedo,
                   ``cooktorrance.h``, ``low.h``, ``fresnel_cook.h``           f0 = ((η−1)/(η+1))² (approximate:
                                                                               Schlick ≠ Cook's Fresnel)
=================  ==========================================================  ====================================

Two more models have no brdffit counterpart; :func:`evaluate` computes them
as bbm defines them, and :func:`evaluate_csv_row` the two CSV tables as
dj_brdf does (the same formulas; directions in the local frame, N = +z):

=================  ==========================================================  ====================================
model              definition (1/sr; 0 below the horizon)                      tables, functions
=================  ==========================================================  ====================================
Bagher (SGD)       ρd/π + ρs F(ωi·H) D(θh) G1(θi) G1(θo) / (π (N·ωi)(N·ωo)),   ``bagher_sgd.fit`` (bbm ``bagher.h``,
                   D = K e^(−x) / (π x^p cos⁴θh), x = α + tan²θh/α;            ``ndf/sgd.h``), ``sgd_merl_params.csv``
                   G1(θ) = 1 + Λ(1 − exp(c (θ − θ0)^k)) for θ > θ0, else 1;    (dj_brdf ``sgd``); :func:`sgd_brdf`
                   F(c) = f0 − f1 c + (1 − c)⁵ (1 − f0)
LowMicrofacetFit   kd/π + A (1 + B(1 − N·H))^(−C) G_V F_Cook(η, ωi·H)          ``low_lowmicrofacet_E2.fit`` (bbm
(ABC)              / (π (N·ωi)(N·ωo)), G_V as in Cook–Torrance                 ``low.h``), ``abc_merl_params.csv``
                                                                               (dj_brdf ``abc``); :func:`abc_brdf`
=================  ==========================================================  ====================================

Parameters (every SGD one is RGB; the ``.fit`` name, then the CSV column):

* SGD: ρd (Lambertian ``albedo``, ``rhoD_*``) and ρs (``albedo``, ``rhoS_*``)
  unitless scales; α (``alpha``) and p (``p``) the distribution's width
  (in tan²θh, unitless) and power; K (``K``, ``kap_*``) its fitted scale,
  unitless, in place of a normalisation; f0, f1 (``eta[0]``, ``eta[1]``;
  ``f0_*``, ``f1_*``) the Fresnel terms; Λ (``Lambda``, ``lambda_*``), c, k
  (unitless) and θ0 (radians, may be negative) the fitted shadowing.
  ``error_*``: dj_brdf's per-channel fit error, not a parameter.
* ABC: kd (``kD_*``) the Lambertian albedo; A (RGB) the unnormalised height
  of D (the lobe at normal incidence is A·F(η, 1)/π, in 1/sr), B (unitless)
  and C (a power) scalars; η (``eta``, ``ior``) the index of Cook's
  Fresnel, scalar (99.99 for four metals).

The two SGD tables are the same fits except chrome (dj_brdf's row differs
in α, p, K and blue c, k) and chrome-steel (red and green c, k); dj_brdf
also caps c at 1e38.  Those c, k act only at θi or θo > 85° (first at
85.9° on the test grid), so on θ ≤ 85° only chrome evaluates differently.  The ABC CSV is
``low_lowmicrofacet_E2.fit`` with kd to 6 decimals instead of 4.  bbm does
not clamp G1, dj_brdf clamps it to [0, 1]; no line leaves [0, 1] below 90°,
so the two agree (``tests/unit/test_published_sgd_abc.py``).  The SGD
Fresnel F goes below 0 at ωi·H → 1 where f1 > f0 (blue-fabric,
white-fabric2, white-paint); the total BRDF stays ≥ 0 on the tested pairs.

**NganBlinnPhong.**  bbm evaluates it as a mirror-direction Phong lobe, but
the tabulated sharpness (e.g. 13,700 for blue-acrylic) only reproduces the
measured highlight when read as a half-vector lobe: (R·V)^n is about
(N·H)^{4n}, so the mirror reading is four times too narrow and its peak
energy far too small (``tests/unit/test_datasets.py`` measures both against
the NBRDF).  :func:`evaluate` uses the half-vector reading by default
(``blinn_phong="half"``); ``"mirror"`` gives bbm's literal one.

:func:`evaluate` computes every supported published model exactly as bbm
defines it (including Cook's Fresnel for LowCookTorrance), so published
errors are not affected by the conversion.
"""

from __future__ import annotations

import csv
import re
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

TABLES = ("ngan_cooktorrance", "ngan_ward", "ngan_blinnphong", "ngan_ashikhminshirley", "ngan_he",
          "ngan_lafortune", "ngan_wardduer", "low_cooktorrance_E1", "low_cooktorrance_E2",
          "low_ashikhminshirley_E1", "low_ashikhminshirley_E2", "low_lowmicrofacet_E2", "low_lowsmooth_E2",
          "bagher_sgd")
CSV_TABLES = ("abc_merl_params", "sgd_merl_params")
# bbm model -> (brdffit model, roughness parameter in the table, the paper's metric as a brdffit loss)
CONVERTIBLE = {
    "NganCookTorrance": ("cook_torrance", "roughness", "ngan"),
    "NganWard": ("ward", "roughness", "ngan"),
    "NganBlinnPhong": ("blinn_phong", "sharpness", "ngan"),
    "LowCookTorrance": ("cook_torrance", "roughness", None),  # E1 or E2: from the table's name
}
# models :func:`evaluate` computes: the convertible ones, and two that brdffit has no counterpart for
EVALUABLE = (*CONVERTIBLE, "Bagher", "LowMicrofacetFit")
SOURCES = {
    "ngan": "Ngan, Durand & Matusik 2005, 'Experimental Analysis of BRDF Models', EGSR; via bsdfbenchmark/bbm fits/",
    "low": "Löw, Kronander, Ynnerman & Unger 2012, 'BRDF models for accurate and efficient rendering of glossy "
           "surfaces', ACM TOG 31(1); via bsdfbenchmark/bbm fits/",
    "bagher": "Bagher, Soler & Holzschuch 2012, 'Accurate fitting of measured reflectances using a Shifted Gamma "
              "micro-facet distribution', CGF 31(4); via bsdfbenchmark/bbm fits/",
}


@dataclass(frozen=True)
class PublishedFit:
    """One line of a published table: ``diffuse`` (r, g, b) Lambertian albedo and the lobe's ``params``."""

    material: str
    model: str
    diffuse: tuple[float, float, float]
    params: dict[str, Any] = field(hash=False)
    table: str = ""
    line: int = 0

    @property
    def metric(self) -> str | None:
        """The paper's error metric as a brdffit loss (``ngan``, ``low_e1``, ``low_e2``), if known."""
        if self.table.startswith("ngan_"):
            return "ngan"
        for suffix, loss in (("_E1", "low_e1"), ("_E2", "low_e2")):
            if self.table.endswith(suffix):
                return loss
        return None


class TableError(ValueError):
    """A published table line that cannot be parsed: ``file:line: what``."""


# -- parsing -----------------------------------------------------------------------

_TOKEN = re.compile(r"\s*(?:(?P<number>[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)|(?P<name>[A-Za-z_][\w\-]*)|"
                    r"(?P<punct>[()\[\],=]))")


def _tokens(text: str, where: str):
    position, out = 0, []
    text = text.rstrip()
    while position < len(text):
        match = _TOKEN.match(text, position)
        if not match or match.end() == position:
            raise TableError(f"{where}: cannot read {text[position:position + 20]!r}")
        kind = match.lastgroup
        out.append((kind, match.group(kind)))
        position = match.end()
    return out


class _Parser:
    def __init__(self, tokens, where):
        self.tokens, self.i, self.where = tokens, 0, where

    def peek(self):
        return self.tokens[self.i] if self.i < len(self.tokens) else (None, None)

    def take(self, kind=None, value=None):
        token = self.peek()
        if token[0] is None or (kind and token[0] != kind) or (value and token[1] != value):
            raise TableError(f"{self.where}: expected {value or kind}, found {token[1]!r}")
        self.i += 1
        return token[1]

    def value(self):
        kind, text = self.peek()
        if kind == "number":
            self.i += 1
            return float(text)
        if text == "[":
            self.take(value="[")
            items = [self.value()]
            while self.peek()[1] == ",":
                self.take(value=",")
                items.append(self.value())
            self.take(value="]")
            return items
        if kind == "name":
            return self.call()
        raise TableError(f"{self.where}: expected a value, found {text!r}")

    def call(self):
        name = self.take("name")
        self.take(value="(")
        args, kwargs = [], {}
        while self.peek()[1] != ")":
            if self.peek()[0] == "name" and self.tokens[self.i + 1][1] == "=":
                key = self.take("name")
                self.take(value="=")
                kwargs[key] = self.value()
            else:
                args.append(self.value())
            if self.peek()[1] == ",":
                self.take(value=",")
            elif self.peek()[1] != ")":
                raise TableError(f"{self.where}: expected ',' or ')', found {self.peek()[1]!r}")
        self.take(value=")")
        return (name, args, kwargs)


def parse_line(text: str, table: str = "", line: int = 0) -> PublishedFit:
    """Parse one ``name = Aggregate(Lambertian(albedo = […]), Model(…))`` line."""
    where = f"{table or 'table'}:{line}"
    parser = _Parser(_tokens(text, where), where)
    material = parser.take("name")
    parser.take(value="=")
    name, args, kwargs = parser.call()
    if parser.peek()[0] is not None:
        raise TableError(f"{where}: unexpected {parser.peek()[1]!r} after the model")
    if name != "Aggregate" or len(args) != 2 or kwargs:
        raise TableError(f"{where}: expected Aggregate(Lambertian(...), Model(...))")
    (diffuse_name, diffuse_args, diffuse_kwargs), (model, lobe_args, lobe_kwargs) = args
    if diffuse_name != "Lambertian" or diffuse_args or set(diffuse_kwargs) != {"albedo"}:
        raise TableError(f"{where}: the first component must be Lambertian(albedo = [r, g, b])")
    albedo = diffuse_kwargs["albedo"]
    if not (isinstance(albedo, list) and len(albedo) == 3 and all(isinstance(v, float) for v in albedo)):
        raise TableError(f"{where}: the Lambertian albedo must be [r, g, b]")
    if lobe_args:
        raise TableError(f"{where}: {model}: parameters must be named")
    return PublishedFit(material, model, tuple(albedo), lobe_kwargs, table, line)


def _table_path(name: str) -> Path:
    return Path(str(resources.files(__package__).joinpath("data").joinpath("published_fits").joinpath(name)))


def read_table(name_or_path) -> list[PublishedFit]:
    """Every fit of a ``.fit`` table: a shipped name (:data:`TABLES`, e.g. ``"ngan_ward"``) or a path."""
    path = Path(name_or_path)
    if not path.suffix and str(name_or_path) in TABLES:
        path = _table_path(f"{name_or_path}.fit")
    elif not path.exists():
        raise ValueError(f"unknown table {name_or_path!r}; shipped tables: {', '.join(TABLES)}")
    fits = []
    for number, raw in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        if raw.strip() and not raw.lstrip().startswith("#"):
            fits.append(parse_line(raw, path.stem, number))
    return fits


def read_csv_table(name: str) -> list[dict[str, Any]]:
    """A shipped CSV table (:data:`CSV_TABLES`) as dicts: ``name`` (and ``otherName``) text, the rest floats."""
    if name not in CSV_TABLES:
        raise ValueError(f"unknown CSV table {name!r}; shipped: {', '.join(CSV_TABLES)}")
    path = _table_path(f"{name}.csv")
    rows = []
    with path.open(encoding="utf-8", newline="") as stream:
        for number, row in enumerate(csv.DictReader(stream), 2):
            try:
                rows.append({k: (v if k in ("name", "otherName") else float(v)) for k, v in row.items()})
            except (TypeError, ValueError):
                raise TableError(f"{path.name}:{number}: a cell is missing or not a number") from None
    return rows


def fits_by_material(table: str) -> dict[str, PublishedFit]:
    return {fit.material: fit for fit in read_table(table)}


# -- conversions -------------------------------------------------------------------

def _rgb(value) -> np.ndarray:
    array = np.asarray(value, float)
    return np.broadcast_to(array, (3,)).copy()


def cook_fresnel(eta, cos_theta):
    """Cook & Torrance 1982's unpolarised Fresnel reflectance for index ``eta`` (bbm ``fresnel_cook.h``)."""
    g = np.sqrt(np.clip(eta * eta + cos_theta * cos_theta - 1.0, 0.0, None))
    a = (g - cos_theta) / (g + cos_theta)
    b = (cos_theta * (g + cos_theta) - 1.0) / (cos_theta * (g - cos_theta) + 1.0)
    return np.maximum(0.5 * a * a * (1.0 + b * b), 0.0)


def to_brdffit(fit: PublishedFit) -> tuple[str, dict[str, float], bool]:
    """(brdffit model name, RGB parameters, exact) for a published fit (see the module table).

    ``exact`` is False where brdffit's model can only approximate the
    published one (LowCookTorrance: Cook's Fresnel replaced by Schlick's).
    """
    if fit.model not in CONVERTIBLE:
        raise ValueError(f"{fit.table}:{fit.line}: {fit.model} has no brdffit counterpart; convertible: "
                         f"{', '.join(CONVERTIBLE)}")
    p = fit.params
    params = {f"kd_{c}": v for c, v in zip("rgb", fit.diffuse)}
    albedo = _rgb(p["albedo"])
    if fit.model == "NganCookTorrance":
        scale, shape, exact = 4.0 / np.pi, {"sigma": p["roughness"], "f0": p["eta"]}, True
    elif fit.model == "NganWard":
        scale, shape, exact = 1.0, {"alpha_x": p["roughness"], "alpha_y": p["roughness"]}, True
    elif fit.model == "NganBlinnPhong":
        scale, shape, exact = 4.0, {"n": p["sharpness"]}, True
    else:  # LowCookTorrance
        eta = float(p["eta"])
        scale, shape, exact = 4.0, {"sigma": p["roughness"], "f0": ((eta - 1.0) / (eta + 1.0)) ** 2}, False
    params.update({f"ks_{c}": float(scale * a) for c, a in zip("rgb", albedo)})
    params.update({k: float(v) for k, v in shape.items()})
    name = CONVERTIBLE[fit.model][0]
    from ..models import get

    for key, value in shape.items():
        spec = get(name).spec[key]
        if not spec.lower <= value <= spec.upper:
            raise ValueError(f"{fit.table}:{fit.line}: {fit.material}: {key} = {value:g} is outside brdffit's "
                             f"range [{spec.lower:g}, {spec.upper:g}] for {name}")
    return name, params, exact


def roughness(fit: PublishedFit) -> float:
    """The fit's roughness in its table's own parameter (m or α; n for Blinn–Phong)."""
    return float(fit.params[CONVERTIBLE[fit.model][1]])


def _pairs(wi, wo):
    """Shared geometry: (valid, N·ωi, N·ωo, N·H, ωi·H, ωo·H); the cosines are 1 where not valid."""
    wi, wo = np.broadcast_arrays(np.asarray(wi, float), np.asarray(wo, float))
    valid = (wi[..., 2] > 0) & (wo[..., 2] > 0)
    ci, co = np.where(valid, wi[..., 2], 1.0), np.where(valid, wo[..., 2], 1.0)
    h = wi + wo
    h = h / np.maximum(np.linalg.norm(h, axis=-1, keepdims=True), 1e-300)
    cos_h = np.clip(h[..., 2], 1e-12, 1.0)
    cos_ih = np.where(valid, np.clip(np.sum(wi * h, axis=-1), 1e-12, 1.0), 1.0)
    cos_oh = np.where(valid, np.clip(np.sum(wo * h, axis=-1), 1e-12, 1.0), 1.0)
    return valid, ci, co, cos_h, cos_ih, cos_oh


def _v_cavity(ci, co, cos_h, cos_ih, cos_oh) -> np.ndarray:
    """The V-cavity G = min(1, 2 (N·H)(N·ωi)/(ωi·H), 2 (N·H)(N·ωo)/(ωo·H)) (bbm ``maskingshadowing/vgroove.h``)."""
    return np.minimum(1.0, np.minimum(2.0 * cos_h * ci / cos_ih, 2.0 * cos_h * co / cos_oh))


def evaluate(fit: PublishedFit, wi, wo, *, blinn_phong: str = "half") -> np.ndarray:
    """The published BRDF (..., 3) in 1/sr at unit-vector pairs, as bbm defines it (numpy).

    Lambertian albedo/π plus the lobe; 0 where N·ωi ≤ 0 or N·ωo ≤ 0.
    Bagher (``bagher_sgd``) goes to :func:`sgd_brdf` and LowMicrofacetFit
    (``low_lowmicrofacet_E2``) to :func:`abc_brdf`; every model in
    :data:`EVALUABLE` is supported.  ``blinn_phong``: ``"half"`` (default, (N·H)^n, see the module docstring)
    or ``"mirror"`` (bbm's literal Phong alias, (R·V)^n).
    """
    if fit.model == "Bagher":
        return sgd_brdf(wi, wo, **sgd_parameters(fit))
    if fit.model == "LowMicrofacetFit":
        return abc_brdf(wi, wo, **abc_parameters(fit))
    if fit.model not in CONVERTIBLE:
        raise ValueError(f"no evaluator for {fit.model}; supported: {', '.join(EVALUABLE)}")
    wi, wo = np.broadcast_arrays(np.asarray(wi, float), np.asarray(wo, float))
    valid, ci, co, cos_h, cos_ih, cos_oh = _pairs(wi, wo)
    tan2 = (1.0 - cos_h**2) / cos_h**2
    p = fit.params
    albedo = _rgb(p["albedo"])
    if fit.model in ("NganCookTorrance", "LowCookTorrance"):
        m = float(p["roughness"])
        d = np.exp(-tan2 / m**2) / (m**2 * cos_h**4)  # bbm beckmann eval without its 1/π
        if fit.model == "NganCookTorrance":
            d = d / np.pi  # Normalize = true in ngan.h
        g = _v_cavity(ci, co, cos_h, cos_ih, cos_oh)
        c = 0.5 * (cos_ih + cos_oh)
        if fit.model == "NganCookTorrance":
            f = float(p["eta"]) + (1.0 - float(p["eta"])) * (1.0 - c) ** 5
        else:
            f = cook_fresnel(float(p["eta"]), c)
        lobe = d * g * f / np.pi / (ci * co)
    elif fit.model == "NganWard":
        a = float(p["roughness"])
        lobe = np.exp(-tan2 / a**2) / (4.0 * np.pi * np.sqrt(ci * co) * a * a)
    else:  # NganBlinnPhong
        n = float(p["sharpness"])
        if blinn_phong == "half":
            cosine = cos_h
        elif blinn_phong == "mirror":
            mirror = np.stack([-wi[..., 0], -wi[..., 1], wi[..., 2]], axis=-1)
            cosine = np.clip(np.sum(mirror * wo, axis=-1), 0.0, 1.0)
        else:
            raise ValueError(f"blinn_phong must be 'half' or 'mirror', not {blinn_phong!r}")
        lobe = (n + 2.0) / (2.0 * np.pi) * cosine**n
    value = np.asarray(fit.diffuse) / np.pi + albedo * lobe[..., None]
    return np.where(valid[..., None], value, 0.0)


# -- Bagher 2012 (shifted gamma) and Löw 2012 (ABC): models brdffit has no counterpart for -------

def sgd_ndf(cos_h, alpha, p, K) -> np.ndarray:
    """Bagher's shifted gamma distribution (..., 3) in 1/sr, per channel (bbm ``include/ndf/sgd.h``)::

        D(θh) = K · exp(−x) / (π x^p cos⁴θh),   x = α + tan²θh / α

    ``K`` is the fitted scale that stands in for the normalisation
    (dj_brdf ``sgd__ndf`` is the same expression).
    """
    c2 = np.asarray(cos_h, float)[..., None] ** 2
    x = alpha + (1.0 - c2) / c2 / alpha
    return K * np.exp(-x) / (np.pi * x**p * c2 * c2)


def sgd_g1(theta, Lambda, c, k, theta0) -> np.ndarray:
    """Bagher's fitted one-direction shadowing (..., 3) at polar angle ``theta`` (radians)::

        G1(θ) = 1 + Λ (1 − exp(c (θ − θ0)^k))   for θ > θ0,   1 otherwise,

    clamped to [0, 1] as in dj_brdf ``sgd__g1`` (bbm ``include/ndf/sgd.h``
    does not clamp; over θ < 90° no line of either shipped table leaves
    [0, 1], which ``tests/unit/test_published_sgd_abc.py`` checks, so the two
    agree).  Overflow of exp (c up to 1e91 in ``bagher_sgd.fit``) gives 0.
    """
    x = np.maximum(np.asarray(theta, float)[..., None] - theta0, 0.0)
    with np.errstate(over="ignore", invalid="ignore"):
        g = 1.0 + Lambda * (1.0 - np.exp(c * x**k))
    return np.where(np.isnan(g), 0.0, np.clip(g, 0.0, 1.0))


def sgd_fresnel(cos_d, f0, f1) -> np.ndarray:
    """Bagher's modified Schlick Fresnel (..., 3) at c = ωi·H (bbm ``bagher.h``, dj_brdf ``fresnel::sgd``)::

        F(c) = f0 − f1 c + (1 − c)⁵ (1 − f0)

    Not bounded to [0, 1]: where f1 > f0 it is negative at c → 1 (blue-fabric,
    white-fabric2, white-paint in the shipped tables).
    """
    c = np.asarray(cos_d, float)[..., None]
    return f0 - f1 * c + (1.0 - c) ** 5 * (1.0 - f0)


def sgd_brdf(wi, wo, *, diffuse, specular, alpha, p, f0, f1, K, Lambda, c, k, theta0) -> np.ndarray:
    """Bagher, Soler & Holzschuch 2012's shifted-gamma BRDF (..., 3) in 1/sr; 0 below the horizon.

    ::

        f = ρd/π + ρs · F(ωi·H) D(θh) G1(θi) G1(θo) / (π (N·ωi)(N·ωo))

    with :func:`sgd_ndf`, :func:`sgd_g1`, :func:`sgd_fresnel`; every
    parameter is an RGB triple.  This is bbm's ``Aggregate(Lambertian,
    Bagher)`` (``include/bsdfmodel/bagher.h``: a microfacet model with the
    SGD, uncorrelated G1·G1, Bagher's Fresnel and normalisation π, scaled by
    ρs) and jdupuy/dj_brdf ``dj_brdf.h`` ``sgd::eval`` (identical but for
    dj_brdf's clamp of G1, see :func:`sgd_g1`).
    """
    valid, ci, co, cos_h, cos_ih, cos_oh = _pairs(wi, wo)
    shadow = sgd_g1(np.arccos(ci), Lambda, c, k, theta0) * sgd_g1(np.arccos(co), Lambda, c, k, theta0)
    fresnel = sgd_fresnel(0.5 * (cos_ih + cos_oh), f0, f1)
    lobe = specular * fresnel * sgd_ndf(cos_h, alpha, p, K) * shadow / (np.pi * (ci * co)[..., None])
    return np.where(valid[..., None], np.asarray(diffuse) / np.pi + lobe, 0.0)


def abc_brdf(wi, wo, *, diffuse, A, B, C, eta) -> np.ndarray:
    """Löw et al. 2012's microfacet model with the ABC distribution (..., 3) in 1/sr; 0 below the horizon.

    ::

        f = kd/π + A (1 + B (1 − N·H))^(−C) · G_V · F_Cook(η, ωi·H) / (π (N·ωi)(N·ωo))
        G_V = min(1, 2 (N·H)(N·ωi)/(ωi·H), 2 (N·H)(N·ωo)/(ωo·H))

    ``A`` is RGB, ``B``, ``C`` and the index ``eta`` are scalars; A is not
    normalised (D is not a true NDF).  The 1/π is the normalisation of
    Löw's supplemental fits (bbm ``include/bsdfmodel/low.h``
    ``LowMicrofacetFit`` = ``lowmicrofacet.h`` with ``microfacet_n::Cook``;
    ``include/ndf/low.h``, ``include/maskingshadowing/vgroove.h``,
    ``include/bbm/fresnel_cook.h``); jdupuy/dj_brdf ``dj_brdf.h``
    ``abc::eval`` is the same formula (unpolarised Fresnel = :func:`cook_fresnel`).
    """
    valid, ci, co, cos_h, cos_ih, cos_oh = _pairs(wi, wo)
    d = np.asarray(A, float) * ((1.0 + B * (1.0 - cos_h)) ** (-C))[..., None]
    g = _v_cavity(ci, co, cos_h, cos_ih, cos_oh)
    f = cook_fresnel(float(eta), 0.5 * (cos_ih + cos_oh))
    lobe = d * (g * f / (np.pi * ci * co))[..., None]
    return np.where(valid[..., None], np.asarray(diffuse) / np.pi + lobe, 0.0)


SGD_COLUMNS = {"diffuse": "rhoD", "specular": "rhoS", "alpha": "alpha", "p": "p", "f0": "f0", "f1": "f1",
               "K": "kap", "Lambda": "lambda", "c": "c", "k": "k", "theta0": "theta0"}


def sgd_parameters(source) -> dict[str, np.ndarray]:
    """:func:`sgd_brdf`'s keyword arguments (RGB arrays) from a Bagher line or a ``sgd_merl_params`` row.

    ``.fit``: diffuse = Lambertian albedo, specular = albedo, f0, f1 =
    eta[0], eta[1], the rest by name; CSV: the ``_r, _g, _b`` columns of
    :data:`SGD_COLUMNS` (``error_*`` is not a parameter).
    """
    if isinstance(source, PublishedFit):
        if source.model != "Bagher":
            raise ValueError(f"{source.table}:{source.line}: {source.model} is not the Bagher model")
        q = source.params
        values = {"diffuse": source.diffuse, "specular": q["albedo"], "f0": q["eta"][0], "f1": q["eta"][1],
                  **{key: q[key] for key in ("alpha", "p", "K", "Lambda", "c", "k", "theta0")}}
    else:
        values = {key: [source[f"{column}_{c}"] for c in "rgb"] for key, column in SGD_COLUMNS.items()}
    return {key: _rgb(value) for key, value in values.items()}


def abc_parameters(source) -> dict[str, Any]:
    """:func:`abc_brdf`'s keyword arguments from a LowMicrofacetFit line or an ``abc_merl_params`` row."""
    if isinstance(source, PublishedFit):
        if source.model != "LowMicrofacetFit":
            raise ValueError(f"{source.table}:{source.line}: {source.model} is not Löw's ABC model")
        q = source.params
        return {"diffuse": _rgb(source.diffuse), "A": _rgb(q["A"]), "B": float(q["B"]), "C": float(q["C"]),
                "eta": float(q["eta"])}
    return {"diffuse": _rgb([source[f"kD_{c}"] for c in "rgb"]), "A": _rgb([source[f"A_{c}"] for c in "rgb"]),
            "B": float(source["B"]), "C": float(source["C"]), "eta": float(source["ior"])}


def csv_rows_by_material(table: str) -> dict[str, dict[str, Any]]:
    """A shipped CSV table's rows by MERL material name (the ``name`` column)."""
    return {row["name"]: row for row in read_csv_table(table)}


def evaluate_csv_row(table: str, row, wi, wo) -> np.ndarray:
    """The BRDF (..., 3) in 1/sr of one row of a shipped CSV table, as jdupuy/dj_brdf evaluates it.

    ``table``: ``"sgd_merl_params"`` (:func:`sgd_brdf`) or
    ``"abc_merl_params"`` (:func:`abc_brdf`); ``row``: a dict from
    :func:`read_csv_table` or a material name.
    """
    if table not in CSV_TABLES:
        raise ValueError(f"unknown CSV table {table!r}; shipped: {', '.join(CSV_TABLES)}")
    if isinstance(row, str):
        rows = csv_rows_by_material(table)
        if row not in rows:
            raise ValueError(f"{table}: no row for material {row!r}")
        row = rows[row]
    if table == "sgd_merl_params":
        return sgd_brdf(wi, wo, **sgd_parameters(row))
    return abc_brdf(wi, wo, **abc_parameters(row))
