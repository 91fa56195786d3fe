"""``brdffit posterior FILE --model a,b``: every posterior sampled, then ranked by PSIS-LOO, as a user runs it."""

import json

import data_synth
from brdffit.io import write_csv
from tests.cli_run import run

TWO_LOBES = {"kd": 0.1, "ks": 0.8, "sigma_0": 0.08, "sigma_1": 0.35, "w_0": 0.4}


def test_several_models_are_ranked_in_the_text_the_json_and_the_report(tmp_path, capsys):
    design = data_synth.make_design("in_plane", theta_i=[10, 30, 50, 70], step=4.0, theta_max=80.0, retro_hole=3.0)
    m = data_synth.synthesize("beckmann+beckmann", TWO_LOBES, design, data_synth.Noise(relative=0.03), seed=2)
    data = write_csv(m, tmp_path / "two.csv")
    report, summary = tmp_path / "rep", tmp_path / "ev.json"
    argv = ["posterior", data, "--model", "beckmann,beckmann+beckmann", "--steps", "300", "--walkers", "16"]
    code, out, err = run(capsys, *argv, "--report", report, "--json", summary, "--quiet")
    # 300 steps are short of 50 τ: exit code 3, the ranking written all the same
    assert code == 3 and "not converged: beckmann, beckmann+beckmann" in err, err
    assert "[[Model evidence]] PSIS-LOO over" in out and "beckmann+beckmann is clearly preferred over beckmann" in out
    assert out.count("[[Posterior]]") == 2 and "P(max directional albedo > 1)" in out
    ranking = json.loads(summary.read_text())["evidence"]["ranking"]
    assert [row["model"] for row in ranking] == ["beckmann+beckmann", "beckmann"]
    assert ranking[1]["elpd_diff"] > 4 * ranking[1]["dse"] and abs(sum(r["weight"] for r in ranking) - 1) < 1e-9
    page = (report / "report.html").read_text()
    assert "Ranking by PSIS-LOO" in page and 'href="beckmann%2Bbeckmann/report.html"' in page
    for name in ("beckmann", "beckmann+beckmann"):
        assert (report / name / "report.html").exists() and (report / name / "chain.npz").exists()
    assert json.loads((report / "summary.json").read_text())["models"]["beckmann"]["model"] == "beckmann"

    # the folder is never replaced without --force; one chain per checkpoint
    code, _, err = run(capsys, *argv, "--report", report, "--quiet")
    assert code == 2 and "already exists" in err
    code, _, err = run(capsys, *argv, "--json", tmp_path / "x.json", "--checkpoint", tmp_path / "c.h5", "--quiet")
    assert code == 2 and "--checkpoint saves one chain" in err and "Traceback" not in err
