"""``brdffit demo``: the whole job on a synthetic material of known truth.

A two-lobe + diffuse material (a glossy coat over a rougher base, two
Beckmann lobes) is measured on a full-hemisphere design with 2 % relative
noise; every registered model and two two-lobe mixtures are fitted and
ranked; the best model's posterior is sampled; a report folder gets the
data, the JSON results, PNG plots and the posterior report (``posterior/``).
(The application layer may use ``data_synth``; the library never does.)
"""

from __future__ import annotations

import multiprocessing
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from contextlib import ExitStack
from pathlib import Path

import jax

from ._atomic import atomic_folder
from .fitting import compare
from .io import write_csv
from .models import names
from .report import plot_fit_slices, write_json
from .report.posterior_report import write_posterior_report
from .sampling import posterior

TRUTH_MODEL = "beckmann+beckmann"
TRUTH = {"kd": 0.12, "ks": 0.6, "sigma_0": 0.08, "sigma_1": 0.35, "w_0": 0.4, "w_1": 0.6}
DESIGN = {"theta_i": [0, 15, 30, 45, 60, 75], "theta_step": 5.0, "phi_step": 30.0, "theta_max": 80.0, "retro_hole": 3.0}
NOISE = {"relative": 0.02}
MIXTURES = ("beckmann+beckmann", "ggx+ggx")
POSTERIOR_WALKERS = 32
POSTERIOR_STEPS = "auto"  # until 75 τ after burn-in and R̂ ≤ 1.01 (brdffit.posterior)


def run_demo(
    out: Path,
    *,
    seed: int = 0,
    force: bool = False,
    say: Callable[[str], None] = print,
    workers: int = 2,
    progress: bool = False,
):
    """Synthesize, fit every model, rank, and write the report folder ``out`` atomically.

    With ``workers`` > 1 the fits, and the fits' figures, run in spawned processes: a script
    that calls this needs an ``if __name__ == "__main__":`` guard (see ``brdffit.compare``).
    """
    import data_synth

    out = Path(out)
    if out.exists() and not force:
        raise ValueError(f"{out}: already exists (use --force to replace it)")
    start = time.perf_counter()
    design = data_synth.make_design("hemisphere", **DESIGN)
    measurements = data_synth.synthesize(TRUTH_MODEL, TRUTH, design, data_synth.Noise(**NOISE), seed=seed)
    models = list(names()) + list(MIXTURES)
    say(
        f"demo: {len(measurements)} samples of {TRUTH_MODEL} {TRUTH} (hemisphere design, 2% noise, seed {seed});"
        f" fitting {len(models)} models"
    )
    comparison = compare(measurements, models, progress=say, workers=workers)
    best = comparison.best
    say(
        f"demo: sampling the posterior of the best model, {best.model.name} "
        f"({POSTERIOR_WALKERS} walkers, blocks of steps until the chain has converged)"
    )
    best_three = comparison.ranking[:3]
    with atomic_folder(out, overwrite=force) as staging, ExitStack() as background:
        drawing = None
        if workers > 1:
            # the sampler keeps one core (its calls are short); the fits' figures need only the fits,
            # so a second process draws them on the other core meanwhile
            pool = background.enter_context(ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")))
            cache_dir = jax.config.jax_compilation_cache_dir  # pyright: ignore[reportAttributeAccessIssue]  # jax's Config declares no flags
            drawing = pool.submit(draw_fit_figures, measurements, best_three, staging, cache_dir)
        post = posterior(
            measurements,
            best.model,
            fit=best,
            walkers=POSTERIOR_WALKERS,
            steps=POSTERIOR_STEPS,
            seed=seed,
            progress=progress,
        )
        say(post.report())
        elapsed = time.perf_counter() - start
        write_csv(measurements, staging / "measurements.csv")
        write_json(
            {"truth": {"model": TRUTH_MODEL, "params": TRUTH}, "seconds": elapsed, **comparison.to_dict()},
            staging / "ranking.json",
        )
        for rank, result in enumerate(comparison.ranking, 1):
            write_json(result.to_dict(), staging / f"fit_{rank:02d}_{result.model.name}.json")
        write_posterior_report(post, measurements, staging / "posterior")
        text = f"{comparison.table()}\n\nbest model:\n{comparison.best.report()}\n\n{post.report()}\n"
        (staging / "report.txt").write_text(text, encoding="utf-8")
        if drawing is None:
            draw_fit_figures(measurements, best_three, staging)
        else:
            drawing.result()
    return comparison, elapsed


def draw_fit_figures(measurements, best_three, folder: Path, cache_dir: str | None = None) -> None:
    """The in-plane slices of the three best fits together, then of each alone (PNGs in ``folder``).

    ``cache_dir``: JAX's compilation cache of the process that started this one.
    """
    if cache_dir:
        from . import _caches

        _caches.use_compilation_cache(cache_dir)
    plot_fit_slices(
        measurements.select(measurements.in_plane()),
        best_three,
        folder / "slices_best3.png",
        title="brdffit demo: the three best models over the in-plane data",
    )
    for rank, result in enumerate(best_three, 1):
        plot_fit_slices(measurements, [result], folder / f"slices_{rank}_{result.model.name}.png")
