"""docs/performance.md is generated from benchmarks/results/*.json by tools/render_performance.py.

The script runs as a subprocess, as a user runs it (the tests import neither tools/ nor benchmarks/).
"""

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "tools" / "render_performance.py"


def render(*args):
    command = [sys.executable, str(SCRIPT), *args]
    return subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=60, check=False)


def result(benchmark="bench_example", **changes):
    payload = {
        "schema": 1,
        "benchmark": benchmark,
        "script": f"benchmarks/{benchmark}.py",
        "description": "An example benchmark",
        "figures": [
            {
                "what": "time per fit",
                "brdffit": {"value": 3.71, "unit": "ms"},
                "baseline": {"name": "scipy least_squares", "value": 13.9, "unit": "ms"},
                "ratio": {"value": 3.746, "unit": "×", "definition": "baseline time ÷ brdffit time"},
                "target": None,
            },
            {
                "what": "throughput",
                "brdffit": {"value": 23456.0, "unit": "fits/s"},
                "baseline": {"name": "scipy loop", "value": 712.0, "unit": "fits/s"},
                "ratio": {"value": 32.94, "unit": "×", "definition": "brdffit rate ÷ baseline rate"},
                "target": None,
            },
            {
                "what": "total",
                "brdffit": {"value": 10.04, "unit": "s"},
                "baseline": None,
                "ratio": None,
                "target": {"text": "under 60 s", "met": True},
            },
        ],
        "notes": [
            {"what": "status", "value": "converged 10,000", "unit": ""},
            {"what": "peak memory", "value": 1810.4, "unit": "MB"},
        ],
        "date": "2026-12-16T09:00:00Z",
        "duration_s": 42.0,
        "machine": {
            "platform": "Linux-test",
            "cpu": "Test CPU @ 2.00GHz",
            "cores": 2,
            "memory_gib": 23.5,
            "python": "3.11.7",
            "numpy": "2.4.6",
            "jax": "0.10.2",
            "jaxlib": "0.10.2",
            "jax_backend": "cpu",
            "jax_devices": ["cpu:0", "cpu:1"],
        },
        "commit": {"sha": "0123456789abcdef0123456789abcdef01234567", "dirty": True},
        "command": f"python benchmarks/{benchmark}.py --n 10000",
    }
    payload.update(changes)
    return payload


def test_the_committed_page_is_what_the_results_render():
    run = render("--check")
    assert run.returncode == 0, run.stderr


def test_the_page_has_each_results_figures(tmp_path):
    results = tmp_path / "results"
    results.mkdir()
    (results / "bench_example.json").write_text(json.dumps(result()), encoding="utf-8")
    (results / "bench_another.json").write_text(json.dumps(result("bench_another")), encoding="utf-8")
    out = tmp_path / "performance.md"

    run = render("--results", str(results), "--out", str(out))
    assert run.returncode == 0, run.stderr
    page = out.read_text(encoding="utf-8")
    assert "do not edit by hand" in page.lower()
    assert "| time per fit | 3.71 ms | 13.9 ms: scipy least_squares | **3.75×** |" in page
    assert "| throughput | 23,456 fits/s | 712 fits/s: scipy loop | **32.9×** |" in page
    assert "| total (target: under 60 s; met) | 10.0 s | — | — |" in page
    assert "status converged 10,000; peak memory 1,810 MB." in page
    assert "2026-12-16T09:00:00Z" in page and "Test CPU @ 2.00GHz; 2 cores" in page
    assert "`0123456789abcdef0123456789abcdef01234567`, with uncommitted changes" in page
    assert "`python benchmarks/bench_example.py --n 10000`" in page
    assert page.index("## bench_another") < page.index("## bench_example")  # sorted by benchmark

    assert render("--results", str(results), "--out", str(out), "--check").returncode == 0
    rendered_again = render("--results", str(results), "--out", str(tmp_path / "again.md"))
    assert rendered_again.returncode == 0 and (tmp_path / "again.md").read_text(encoding="utf-8") == page

    out.write_text(page.replace("3.71 ms", "3.70 ms"), encoding="utf-8")  # a hand edit
    check = render("--results", str(results), "--out", str(out), "--check")
    assert check.returncode == 1
    assert len(check.stderr.strip().splitlines()) == 1 and "out of date" in check.stderr


def test_a_broken_result_is_one_line_that_names_the_file(tmp_path):
    (tmp_path / "bench_bad.json").write_text(json.dumps(result(figures=[{"what": "x"}])), encoding="utf-8")
    run = render("--results", str(tmp_path), "--out", str(tmp_path / "page.md"))
    assert run.returncode == 2
    assert len(run.stderr.strip().splitlines()) == 1 and "bench_bad.json" in run.stderr
    assert not (tmp_path / "page.md").exists()
