"""Regenerate brdffit/datasets/data/nbrdf.npz (and the test reference values) from the NBRDF archives.

    python tools/regen_nbrdf.py [--archives ../shared/data/nbrdf] [--reference tests/data/nbrdf_reference.json]

The archives are Sztrajman et al. 2021, "Neural BRDF Representation and
Importance Sampling" (repository asztr/Neural-BRDF, folder ``data/``, MIT;
the licence is copied to brdffit/datasets/data/LICENSE.nbrdf).  Each
material is ``<name>.h5`` (Keras weights ``dense_{1,2,3}/dense_{k}/kernel:0``
and ``bias:0``, float32) and ``<name>.json`` (the architecture, checked here:
Dense(21, relu) → Dense(21, relu) → Dense(3, linear) → Lambda(exp(x) − 1)).

This is the only place that needs h5py (a dependency of h5netcdf, already in
brdffit's environment): the package reads the .npz, and a user's clone needs
neither h5py nor the archives.  The .npz holds, per collection C in
{merl, rgl, nielsen}: ``C/names`` (M,) and ``C/W1`` (M, 6, 21), ``C/b1``
(M, 21), ``C/W2`` (M, 21, 21), ``C/b2`` (M, 21), ``C/W3`` (M, 21, 3),
``C/b3`` (M, 3), the weights bit-for-bit as float32.

The reference values are computed here independently of
brdffit.datasets.nbrdf: weights straight from the .h5 files, and the
network input built with the Rodrigues rotations of the original
``binary_to_nbrdf/coords.py`` (io_to_hd), in float64.
"""

from __future__ import annotations

import argparse
import base64
import io
import json
import zipfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
ARCHIVES = {"merl": "merl_nbrdf.zip", "rgl": "rgl-isotropic_nbrdf.zip", "nielsen": "nielsen_nbrdf.zip"}
OUT = ROOT / "brdffit" / "datasets" / "data" / "nbrdf.npz"
REFERENCE = ROOT / "tests" / "data" / "nbrdf_reference.json"
# (material, θi, φi, θo, φo) in degrees: near-specular, off-specular, grazing, below the horizon
REFERENCE_POINTS = [
    ("merl/blue-acrylic", 30.0, 0.0, 30.0, 180.0),
    ("merl/blue-acrylic", 30.0, 0.0, 32.0, 175.0),
    ("merl/blue-acrylic", 10.0, 40.0, 60.0, 100.0),
    ("merl/gold-metallic-paint", 45.0, 0.0, 45.0, 180.0),
    ("merl/gold-metallic-paint", 20.0, 10.0, 70.0, 250.0),
    ("merl/aluminium", 0.0, 0.0, 5.0, 90.0),
    ("merl/aluminium", 60.0, 0.0, 60.0, 180.0),
    ("merl/white-paint", 75.0, 30.0, 80.0, 200.0),
    ("rgl/" + "{first}", 25.0, 0.0, 25.0, 180.0),
    ("nielsen/" + "{first}", 40.0, 0.0, 40.0, 180.0),
    ("merl/blue-acrylic", 30.0, 0.0, 95.0, 180.0),  # ωo below the horizon: 0
]


def _check_architecture(text: str, where: str) -> None:
    config = json.loads(text)["config"]
    layers = config["layers"] if isinstance(config, dict) else config
    got = [(layer["class_name"], layer["config"].get("units"), layer["config"].get("activation")) for layer in layers]
    expected = [("Dense", 21, "relu"), ("Dense", 21, "relu"), ("Dense", 3, "linear"), ("Lambda", None, None)]
    if got != expected:
        raise SystemExit(f"{where}: unexpected architecture {got}")
    code = base64.b64decode(layers[3]["config"]["function"][0])
    if b"exp" not in code:  # the marshalled lambda x_: K.exp(x_) - 1
        raise SystemExit(f"{where}: the output Lambda is not exp(x) - 1")


def read_archive(path: Path):
    import h5py  # only here: see the module docstring

    materials = {}
    with zipfile.ZipFile(path) as archive:
        names = sorted({Path(n).stem for n in archive.namelist() if n.endswith(".h5")})
        folder = {Path(n).stem: str(Path(n).parent) for n in archive.namelist() if n.endswith(".h5")}
        for name in names:
            _check_architecture(archive.read(f"{folder[name]}/{name}.json").decode(), f"{path.name}:{name}.json")
            with h5py.File(io.BytesIO(archive.read(f"{folder[name]}/{name}.h5")), "r") as h5:
                weights = {}
                for k in (1, 2, 3):
                    group = h5[f"dense_{k}"][f"dense_{k}"]
                    weights[f"W{k}"] = np.asarray(group["kernel:0"], np.float32)
                    weights[f"b{k}"] = np.asarray(group["bias:0"], np.float32)
            materials[name] = weights
    return materials


def _rotate(v, axis, angle):
    """Rodrigues' rotation, as coords.rotate_vector of the NBRDF repository (vectors as (3,) arrays)."""
    return v * np.cos(angle) + axis * np.dot(axis, v) * (1 - np.cos(angle)) + np.cross(axis, v) * np.sin(angle)


def reference_value(weights, theta_i, phi_i, theta_o, phi_o):
    t = np.deg2rad([theta_i, phi_i, theta_o, phi_o])
    wi = np.array([np.sin(t[0]) * np.cos(t[1]), np.sin(t[0]) * np.sin(t[1]), np.cos(t[0])])
    wo = np.array([np.sin(t[2]) * np.cos(t[3]), np.sin(t[2]) * np.sin(t[3]), np.cos(t[2])])
    if wi[2] <= 0 or wo[2] <= 0:
        return [0.0, 0.0, 0.0]
    half = (wi + wo) / np.linalg.norm(wi + wo)
    theta_h, phi_h = np.arctan2(np.hypot(half[0], half[1]), half[2]), np.arctan2(half[1], half[0])
    diff = _rotate(_rotate(wi, np.array([0.0, 0.0, 1.0]), -phi_h), np.array([0.0, 1.0, 0.0]), -theta_h)
    x = np.array([np.sin(theta_h), 0.0, np.cos(theta_h), *diff])
    w = {k: np.asarray(v, np.float64) for k, v in weights.items()}
    y = np.maximum(x @ w["W1"] + w["b1"], 0.0)
    y = np.maximum(y @ w["W2"] + w["b2"], 0.0)
    return list(np.exp(y @ w["W3"] + w["b3"]) - 1.0)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--archives", default=str(ROOT.parent / "shared" / "data" / "nbrdf"))
    parser.add_argument("--out", default=str(OUT))
    parser.add_argument("--reference", default=str(REFERENCE))
    args = parser.parse_args(argv)
    arrays, collections = {}, {}
    for collection, filename in ARCHIVES.items():
        materials = read_archive(Path(args.archives) / filename)
        collections[collection] = materials
        names = sorted(materials)
        arrays[f"{collection}/names"] = np.array(names)
        for key in ("W1", "b1", "W2", "b2", "W3", "b3"):
            arrays[f"{collection}/{key}"] = np.stack([materials[n][key] for n in names])
        print(f"{collection}: {len(names)} materials from {filename}")
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(args.out, **arrays)
    print(f"wrote {args.out} ({Path(args.out).stat().st_size / 1024:.0f} KiB)")

    points = []
    for material, *angles in REFERENCE_POINTS:
        collection, name = material.split("/")
        name = name.format(first=sorted(collections[collection])[0])
        value = reference_value(collections[collection][name], *angles)
        points.append(
            {
                "material": f"{collection}/{name}",
                "theta_i": angles[0],
                "phi_i": angles[1],
                "theta_o": angles[2],
                "phi_o": angles[3],
                "rgb": [float(v) for v in value],
            }
        )
    reference = {
        "description": "NBRDF reference values (linear RGB BRDF, 1/sr) at a few directions in degrees",
        "provenance": "tools/regen_nbrdf.py: weights read with h5py from ../shared/data/nbrdf/*.zip (Sztrajman et "
        "al. 2021, asztr/Neural-BRDF, MIT); input built with the Rodrigues rotations of the original "
        "coords.io_to_hd; float64 forward pass",
        "points": points,
    }
    Path(args.reference).write_text(json.dumps(reference, indent=1) + "\n", encoding="utf-8")
    print(f"wrote {args.reference} ({len(points)} points)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
