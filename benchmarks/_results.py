"""What the benchmark scripts share: the result file each one writes, and fresh measured processes.

Every ``benchmarks/bench_*.py`` starts a :class:`Run` before it measures and
calls :meth:`Run.write` at the end, which writes
``benchmarks/results/<benchmark>.json`` atomically (a temporary file in the
same folder, then a rename), replacing that benchmark's previous result.
``tools/render_performance.py`` renders ``docs/performance.md`` from these
files.

A result holds:

- ``benchmark``, ``script`` and a one-line ``description``;
- ``figures``: one entry per measured quantity, ``{"what", "brdffit": {"value",
  "unit"}, "baseline": {"name", "value", "unit"} | null, "ratio": {"value",
  "unit": "×", "definition"} | null, "target": {"text", "met"} | null}``, the
  baseline measured in the same run and the ratio computed from the two;
- ``notes``: other measured values, ``{"what", "value", "unit"}``;
- ``date`` (ISO 8601, UTC, when the run started), ``duration_s``, ``machine``,
  ``commit`` (``git rev-parse HEAD`` and whether the tree had uncommitted
  changes) and ``command`` (``sys.argv`` as a shell line).

Only the standard library is imported at module level; JAX is asked for its
backend and devices when the result is written, after the benchmark has set
its devices up.
"""

from __future__ import annotations

import datetime as _datetime
import json
import os
import platform
import shlex
import subprocess
import sys
import time
from importlib import metadata
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
SCHEMA = 1
SPEED_UP = "baseline time ÷ brdffit time for the same work"


def compared(
    what: str, value: float, unit: str, baseline: str, baseline_value: float, ratio: float, definition: str = SPEED_UP
) -> dict:
    """A figure measured for brdffit and for a baseline in the same run, with their ratio."""
    return {
        "what": what,
        "brdffit": {"value": float(value), "unit": unit},
        "baseline": {"name": baseline, "value": float(baseline_value), "unit": unit},
        "ratio": {"value": float(ratio), "unit": "×", "definition": definition},
        "target": None,
    }


def alone(what: str, value: float, unit: str, target: str | None = None, met: bool | None = None) -> dict:
    """A figure of brdffit's with no baseline (optionally against a stated target)."""
    return {
        "what": what,
        "brdffit": {"value": float(value), "unit": unit},
        "baseline": None,
        "ratio": None,
        "target": None if target is None else {"text": target, "met": bool(met)},
    }


def note(what: str, value, unit: str = "") -> dict:
    """Another measured value: a number or a short text."""
    return {"what": what, "value": value if isinstance(value, str) else float(value), "unit": unit}


def counts(counts: dict) -> str:
    """A dict of counts (a batch's status counts) as one short text: ``"converged 9,999, at_bound 1"``."""
    return ", ".join(f"{name} {int(count):,}" for name, count in counts.items())


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = line.partition(":")
            if key.strip() in ("model name", "Model", "Hardware"):
                return value.strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _memory_gib() -> float | None:
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal:"):
                return round(int(line.split()[1]) / 2**20, 1)
    except (OSError, ValueError, IndexError):
        pass
    return None


def _version(package: str) -> str | None:
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return None


def machine() -> dict:
    """The platform, CPU, cores, memory, Python, package versions and JAX's backend and devices."""
    info = {
        "platform": platform.platform(),
        "cpu": _cpu_model(),
        "cores": os.cpu_count(),
        "memory_gib": _memory_gib(),
        "python": platform.python_version(),
        "numpy": _version("numpy"),
        "jax": _version("jax"),
        "jaxlib": _version("jaxlib"),
    }
    try:
        info["load_average_1m"] = round(os.getloadavg()[0], 2)
    except OSError:
        pass
    if "jax" in sys.modules:  # the benchmark has used JAX: its backend and devices are set up
        import jax

        info["jax_backend"] = jax.default_backend()
        info["jax_devices"] = [str(d) for d in jax.devices()]
    return info


def commit() -> dict:
    """``git rev-parse HEAD`` and whether the work tree has uncommitted changes (untracked files included)."""

    def git(*args):
        return subprocess.run(
            ["git", "--no-optional-locks", *args], cwd=ROOT, capture_output=True, text=True, check=True, timeout=60
        ).stdout

    try:
        return {"sha": git("rev-parse", "HEAD").strip(), "dirty": bool(git("status", "--porcelain").strip())}
    except (OSError, subprocess.SubprocessError):
        return {"sha": None, "dirty": None}


def command() -> str:
    """``sys.argv`` as a shell line, the script's path relative to the repository when it is inside it."""
    argv = list(sys.argv)
    try:
        argv[0] = Path(argv[0]).resolve().relative_to(ROOT).as_posix()
    except (ValueError, IndexError):
        pass
    return shlex.join(["python", *argv])


def uncached_environment(**extra: str) -> dict:
    """``os.environ`` for a fresh process with every compilation cache off (JAX's cache variables
    dropped, ``BRDFFIT_CACHE_DIR=off``) that writes no bytecode; ``extra`` added."""
    env = {k: v for k, v in os.environ.items() if not k.startswith(("JAX_COMPILATION_CACHE", "JAX_PERSISTENT"))}
    return env | {"BRDFFIT_CACHE_DIR": "off", "PYTHONDONTWRITEBYTECODE": "1", **extra}


def process_json(argv, env: dict) -> dict:
    """``python ARGV…`` as a fresh process in ``env``: the JSON object its last line of output prints."""
    out = subprocess.run([sys.executable, *map(str, argv)], env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def write_json(path: Path, payload: dict) -> None:
    """Write ``payload`` as JSON to ``path`` atomically, with brdffit's own writer (``brdffit.report.write_json``)."""
    from brdffit.report import write_json as write_atomically

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_atomically(payload, path, overwrite=True)


class Run:
    """One run of a benchmark: start it before measuring, :meth:`write` its figures at the end."""

    def __init__(self, benchmark: str, description: str, started: tuple[str, float] | None = None):
        self.benchmark = benchmark
        self.description = description
        self.date, self._started = started if started is not None else self.now()

    @staticmethod
    def now() -> tuple[str, float]:
        """(the UTC date in ISO 8601, a perf_counter reading): pass it as ``started`` to date a run from then."""
        date = _datetime.datetime.now(_datetime.UTC).replace(microsecond=0).isoformat()
        return date.replace("+00:00", "Z"), time.perf_counter()

    def write(self, figures: list[dict], notes: list[dict] = (), results: Path = RESULTS) -> Path:
        """Write ``results/<benchmark>.json`` (replacing the previous one) and return its path."""
        payload = {
            "schema": SCHEMA,
            "benchmark": self.benchmark,
            "script": f"benchmarks/{self.benchmark}.py",
            "description": self.description,
            "figures": list(figures),
            "notes": list(notes),
            "date": self.date,
            "duration_s": round(time.perf_counter() - self._started, 1),
            "machine": machine(),
            "commit": commit(),
            "command": command(),
        }
        path = Path(results) / f"{self.benchmark}.json"
        write_json(path, payload)
        print(f"wrote {path.relative_to(ROOT) if path.is_relative_to(ROOT) else path}")
        return path
