"""A posterior carried into renderers: draws read back, sphere grids of draws, exports with intervals and variants."""

import json
import re
from dataclasses import replace

import numpy as np
import pytest

import data_synth
from brdffit.export.posterior import renderer_intervals, renderer_values, variant_paths
from brdffit.report.posterior_report import write_posterior_report
from brdffit.report.validity import physical_validity, posterior_validity
from brdffit.sampling import posterior, read_posterior
from brdffit.svbrdf import render_sphere, render_sphere_grid
from tests.cli_run import run

DESIGN = data_synth.make_design("in_plane", theta_i=[15, 35, 55], step=3.0, theta_max=80.0, retro_hole=3.0)


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    # a wide posterior (10 % noise), so that draws differ visibly
    m = data_synth.synthesize(
        "beckmann", {"kd": 0.1, "ks": 0.6, "sigma": 0.2}, DESIGN, data_synth.Noise(relative=0.1), seed=3
    )
    post = posterior(m, "beckmann", steps=400, walkers=12, progress=False, seed=2)
    post = replace(post, diagnostics={**post.diagnostics, "validity": posterior_validity(post)})  # as the CLI does
    return write_posterior_report(post, m, tmp_path_factory.mktemp("post") / "beckmann")


def test_the_stored_draws_are_the_chain_after_burn_in(folder):
    stored = read_posterior(folder)
    with np.load(folder / "chain.npz") as chain:
        kept = chain["chain"][int(chain["burn"]) :: int(chain["thin"])].reshape(-1, 3)
    np.testing.assert_array_equal(stored.samples, kept)
    draws = stored.draws(5, seed=1)
    assert len(draws) == 5 and all(set(d) == {"kd", "ks", "sigma"} for d in draws)
    assert all(any(np.allclose([d[n] for n in stored.names], row) for row in kept) for d in draws)
    assert stored.median()["sigma"] == pytest.approx(np.median(kept[:, stored.names.index("sigma")]))


def test_folders_that_are_not_a_posterior_are_refused_with_the_reason(tmp_path, folder):
    with pytest.raises(ValueError, match="chain.npz: missing"):
        (tmp_path / "summary.json").write_text(json.dumps({"model": "beckmann"}))
        read_posterior(tmp_path)
    (tmp_path / "summary.json").write_text(json.dumps({"evidence": {}, "models": {"ggx": {}, "beckmann": {}}}))
    with pytest.raises(ValueError, match="a model comparison; give one model's folder, e.g. .*ggx"):
        read_posterior(tmp_path)


def test_a_grid_of_draws_is_each_draw_rendered_alone(folder, tmp_path, capsys):
    stored = read_posterior(folder)
    draws = stored.draws(5, seed=0)
    grid = render_sphere_grid(stored.model, draws, size=24, gap=2)
    assert grid.shape == (2 * 24 + 2, 3 * 24 + 2 * 2, 1)  # 5 draws: 3 columns, 2 rows, 2-pixel gaps
    for index, params in enumerate(draws):
        row, column = divmod(index, 3)
        tile = grid[row * 26 : row * 26 + 24, column * 26 : column * 26 + 24]
        np.testing.assert_array_equal(tile, render_sphere(stored.model, params, 24))
    assert not np.array_equal(render_sphere(stored.model, draws[0], 24), render_sphere(stored.model, draws[1], 24))

    out = tmp_path / "grid.png"
    code, text, err = run(capsys, "render", folder, "--draws", "4", "--size", "32", "--out", out)
    assert code == 0 and out.exists(), err
    assert "4 posterior draws of beckmann" in text and len(re.findall(r"^\s+\d+: kd=", text, re.M)) == 4
    code, _, err = run(capsys, "render", folder, "--draws", "4", "--out", out)
    assert code == 2 and "file exists" in err
    code, _, err = run(capsys, "render", folder.parent, "--draws", "4", "--out", tmp_path / "x.png")
    assert code == 2 and "Traceback" not in err


def test_an_exact_export_carries_the_draws_own_quantiles_and_writes_variants(folder, tmp_path, capsys):
    out = tmp_path / "material.xml"
    variants = variant_paths(out, 2)
    variants[1].write_text("not mine")  # an existing output: refused before anything is written
    code, _, err = run(capsys, "export", folder, "--to", "mitsuba", "--out", out, "--draws", "2")
    assert code == 2 and "file exists" in err and not out.exists() and variants[1].read_text() == "not mine"
    variants[1].unlink()

    code, text, err = run(capsys, "export", folder, "--to", "mitsuba", "--out", out, "--draws", "2", "--seed", "4")
    assert code == 0, err
    assert all(p.exists() for p in variants) and "every conversion exact" in text
    metadata = json.loads(re.search(r"<!-- brdffit export metadata \(JSON\):\n(.*?)\n-->", out.read_text(), re.S)[1])
    intervals = metadata["posterior"]["intervals"]
    # Beckmann to roughconductor: alpha = σ, so alpha's interval is σ's over the same draws
    stored = read_posterior(folder)
    sigma = np.array([d["sigma"] for d in stored.draws(200, seed=4)])
    for label, q in (("q2.5", 2.5), ("q16", 16), ("median", 50), ("q84", 84), ("q97.5", 97.5)):
        assert intervals["alpha_0"][label] == pytest.approx(np.percentile(sigma, q), rel=1e-9)
    assert intervals["alpha_0"]["exported"] == pytest.approx(stored.median()["sigma"])
    assert intervals["alpha_0"]["q2.5"] < intervals["alpha_0"]["q97.5"]
    # physical validity: of the exported median, and the posterior's P(max albedo > 1) carried over
    expected = physical_validity(stored.model, stored.median())
    assert metadata["validity"]["albedo"]["max"] == pytest.approx(expected["albedo"]["max"], rel=1e-12)
    assert metadata["posterior"]["validity"] == stored.validity and stored.validity["p_albedo_above_one"] == 0.0
    assert "physical validity of the fit: max directional albedo" in text
    assert "<h2>Physical validity</h2>" in (folder / "report.html").read_text()
    drawn = [d["sigma"] for d in stored.draws(2, seed=5)]
    for path, sigma_k in zip(variants, drawn):
        assert f'"sigma": {sigma_k!r}' in path.read_text() or f"{sigma_k:.9g}" in path.read_text()


def test_a_refitted_export_is_linearised_and_matches_full_exports_of_draws(folder):
    from brdffit.export import plan
    from brdffit.export.posterior import material_of

    stored = read_posterior(folder)
    median = plan(material_of(stored, stored.median(), "m"), "materialx")
    assert not median.exact
    posterior_meta = renderer_intervals(stored, "materialx", median, draws=100, seed=0)
    assert posterior_meta["method"].startswith("linearised")
    centre = renderer_values(median)
    for key, q in posterior_meta["intervals"].items():
        assert q["q2.5"] <= q["q16"] <= q["median"] <= q["q84"] <= q["q97.5"]
        assert q["exported"] == centre[key]
    # the linear map against a full refit of a point one sd out in every parameter: within a tenth of the 95 % width
    jacobian = posterior_meta["jacobian"]
    spread = dict(zip(stored.names, stored.samples.std(axis=0, ddof=1)))
    far = {**stored.median(), **{n: stored.median()[n] + s for n, s in spread.items()}}
    full = renderer_values(plan(material_of(stored, far, "far"), "materialx"))
    checked = 0
    for key, q in posterior_meta["intervals"].items():
        linear = q["exported"] + sum(jacobian[n][key] * s for n, s in spread.items())
        width = q["q97.5"] - q["q2.5"]
        if width > 1e-6 * max(abs(q["exported"]), 1e-3):
            assert abs(linear - full[key]) <= 0.1 * width, (key, linear, full[key], width)
            checked += 1
    assert checked >= 2
