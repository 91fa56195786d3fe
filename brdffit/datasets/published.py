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
  (public domain); ``read_csv_table``, ``csv_rows_by_material``,
  ``evaluate_csv_row``.

Each ``.fit`` line is ``name = Aggregate(Lambertian(albedo = [r, g, b]),
Model(param = value | [r, g, b] | [[…], […]], …))``; ``read_table``
returns ``PublishedFit`` records.  Each model is defined in bbm's
``include/bsdfmodel/`` headers; the ones brdffit can represent are
converted by ``to_brdffit`` (kd is the Lambertian albedo in both):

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

Two more models have no brdffit counterpart; ``evaluate`` computes them
as bbm defines them, and ``evaluate_csv_row`` the two CSV tables as
dj_brdf does (the same formulas; directions in the local frame, N = +z):

=================  ==========================================================  ====================================
model              definition (1/sr; 0 below the horizon)                      tables, functions
=================  ==========================================================  ====================================
Bagher (SGD)       ρd/π + ρs F(ωi·H) D(θh) G1(θi) G1(θo) / (π (N·ωi)(N·ωo)),   ``bagher_sgd.fit`` (bbm ``bagher.h``,
                   D = K e^(−x) / (π x^p cos⁴θh), x = α + tan²θh/α;            ``ndf/sgd.h``), ``sgd_merl_params.csv``
                   G1(θ) = 1 + Λ(1 − exp(c (θ − θ0)^k)) for θ > θ0, else 1;    (dj_brdf ``sgd``); ``sgd_brdf``
                   F(c) = f0 − f1 c + (1 − c)⁵ (1 − f0)
LowMicrofacetFit   kd/π + A (1 + B(1 − N·H))^(−C) G_V F_Cook(η, ωi·H)          ``low_lowmicrofacet_E2.fit`` (bbm
(ABC)              / (π (N·ωi)(N·ωo)), G_V as in Cook–Torrance                 ``low.h``), ``abc_merl_params.csv``
                                                                               (dj_brdf ``abc``); ``abc_brdf``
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
the NBRDF).  ``evaluate`` uses the half-vector reading by default
(``blinn_phong="half"``); ``"mirror"`` gives bbm's literal one.

``evaluate`` computes every supported published model exactly as bbm
defines it (including Cook's Fresnel for LowCookTorrance), so published
errors are not affected by the conversion.
"""

from ._published_models import CONVERTIBLE, EVALUABLE, evaluate, roughness, to_brdffit
from ._published_tables import (
    CSV_TABLES,
    SOURCES,
    TABLES,
    PublishedFit,
    TableError,
    fits_by_material,
    parse_line,
    read_csv_table,
    read_table,
)
from ._published_terms import cook_fresnel
from ._sgd_abc import (
    SGD_COLUMNS,
    abc_brdf,
    abc_parameters,
    csv_rows_by_material,
    evaluate_csv_row,
    sgd_brdf,
    sgd_fresnel,
    sgd_g1,
    sgd_ndf,
    sgd_parameters,
)

__all__ = [
    "CONVERTIBLE",
    "EVALUABLE",
    "evaluate",
    "roughness",
    "to_brdffit",
    "CSV_TABLES",
    "SOURCES",
    "TABLES",
    "PublishedFit",
    "TableError",
    "fits_by_material",
    "parse_line",
    "read_csv_table",
    "read_table",
    "cook_fresnel",
    "SGD_COLUMNS",
    "abc_brdf",
    "abc_parameters",
    "csv_rows_by_material",
    "evaluate_csv_row",
    "sgd_brdf",
    "sgd_fresnel",
    "sgd_g1",
    "sgd_ndf",
    "sgd_parameters",
]
