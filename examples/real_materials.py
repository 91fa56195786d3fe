"""Real measurements: fit the Starlink and MERL-aluminium in-plane instrument files, and a real material's NBRDF.

Run:  python examples/real_materials.py [OUTPUT_DIR]

1. The three instrument files in examples/data/ (the ``lumos`` convention:
   the zenith is named "phi", in-plane zeniths are signed) are fitted with
   GGX + diffuse, exactly what ``brdffit fit FILE --format lumos --model ggx``
   does, and the fitted curves are drawn over the data (``*_fit.png``).
2. merl/blue-acrylic's NBRDF is measured by a virtual gonioreflectometer
   (MERL-like θh/θd/φd grid, 1 % noise) and fitted with Cook–Torrance under
   Ngan's metric; the fit is set beside Ngan et al. 2005's published
   parameters, evaluated on the same samples.
"""

import sys
from pathlib import Path

import numpy as np

import brdffit
import data_synth
from brdffit.datasets import nbrdf, published

out = Path(sys.argv[1] if len(sys.argv) > 1 else ".")
out.mkdir(parents=True, exist_ok=True)
here = Path(__file__).parent / "data"

for name in ("starlink_chassis_brdf.csv", "starlink_solar_array_brdf.csv", "merl_aluminium_inplane.csv"):
    data = brdffit.read_instrument(here / name, "lumos")
    result = brdffit.fit(data, "ggx", throw=False)
    v, e = result.values, result.stderr
    print(
        f"{name:32s} {len(data):4d} samples: α = {v['alpha']:.4f} ± {e['alpha']:.2g}, kd = {v['kd']:.4g}, "
        f"ks = {v['ks']:.4g}, reduced χ² = {result.statistics['reduced_chi2']:.3g}"
        + ("" if result.converged else "  (NOT CONVERGED)")
    )
    brdffit.report.plot_fit_slices(data, [result], out / name.replace(".csv", "_fit.png"))

design = data_synth.make_design("rusinkiewicz", n_theta_h=24, n_theta_d=12, n_phi_d=12, theta_max=80.0)
data = nbrdf.synthesize_material("merl/blue-acrylic", design, data_synth.Noise(relative=0.01), seed=0)
fit = brdffit.fit(data, "cook_torrance", loss="ngan", throw=False)
paper = published.fits_by_material("ngan_cooktorrance")["blue-acrylic"]
wi, wo = data.directions()
theirs = published.evaluate(paper, wi, wo)
ti, to = np.deg2rad(data.theta_i)[:, None], np.deg2rad(data.theta_o)[:, None]
ngan_l2 = lambda f: float(np.sum(((f - data.values) * np.cos(ti)) ** 2 * np.sin(ti) * np.sin(to)))  # noqa: E731
print(f"\nmerl/blue-acrylic (NBRDF, {len(data)} samples), Cook–Torrance under Ngan's L2:")
print(
    f"  brdffit   σ = {fit.values['sigma']:.4f} ± {fit.stderr['sigma']:.2g}, f0 = {fit.values['f0']:.3f}, "
    f"Ngan L2 = {fit.statistics['ngan_l2']:.4g}"
)
print(
    f"  Ngan 2005 σ = {paper.params['roughness']:.4f}, f0 = {paper.params['eta']:.3f}, Ngan L2 = {ngan_l2(theirs):.4g}"
)
print(f"\nwrote {out}/*_fit.png")
