"""Fit a measurement file, compare models, and use the result.

Run:  python examples/fit_and_compare.py [OUTPUT_DIR]

The measurement here is synthetic (so the truth is known); with your own
data, replace the first block by ``data = brdffit.read_csv("your.csv")``.
"""

import sys
from pathlib import Path

import brdffit
import data_synth

out = Path(sys.argv[1] if len(sys.argv) > 1 else ".")

# a rough metal measured in-plane: kd = 0, GGX α = 0.25, 2 % noise with stderr
design = data_synth.make_design("in_plane", theta_i=[10, 30, 50, 70], step=2.0, theta_max=80.0, retro_hole=3.0)
data = data_synth.synthesize(
    "ggx", {"kd": 0.0, "ks": 0.9, "alpha": 0.25}, design, data_synth.Noise(relative=0.02), seed=7
)

# one model, with its report; kd is driven to its bound and flagged as such
result = brdffit.fit(data, "ggx")
print(result.report())
print(f"\nα = {result.values['alpha']:.4f} ± {result.stderr['alpha']:.4f}  (truth 0.25)")

# the same data under a Fresnel model with f0 held at a typical dielectric value
held = brdffit.fit(data, "cook_torrance", fix={"f0": 0.04}, throw=False)
print(f"cook_torrance with f0 = 0.04: reduced χ² = {held.statistics['reduced_chi2']:.3g}")

# rank several models by AIC
comparison = brdffit.fit(data, ["ggx", "beckmann", "blinn_phong", "ward"])
print("\n" + comparison.table())

# keep the result: JSON for other tools, a plot for people
brdffit.report.write_json(result.to_dict(), out / "ggx_fit.json", overwrite=True)
brdffit.report.plot_fit_slices(data, comparison.ranking[:3], out / "ggx_fit.png")
print(f"\nwrote {out / 'ggx_fit.json'} and {out / 'ggx_fit.png'}")
