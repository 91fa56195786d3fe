"""Shared test set-up: float64, strict dtype promotion, one compilation cache per run, quadrature helpers.

Tests turn on ``jax_enable_x64`` globally (the package itself only uses it
locally, see ``test_numerics.py``).

Compiled programs are shared across the run: the controlling process makes
one empty cache folder per run (``BRDFFIT_CACHE_DIR``, inherited by the
pytest-xdist workers and by every ``brdffit`` command the tests start), and
each worker points JAX's persistent compilation cache at it (and so, through
``JAX_COMPILATION_CACHE_DIR``, does every Python subprocess).  A program
compiled by one test, worker or CLI process is then loaded, not compiled
again, by the next; every run still starts from an empty cache, out of
``$HOME``, and removes it at the end.  ``BRDFFIT_CACHE_DIR=off`` in the
environment runs without it.
"""

import os
import shutil
import tempfile

import jax
import numpy as np
import pytest

_OWN_CACHE = None
if "BRDFFIT_CACHE_DIR" not in os.environ and "PYTEST_XDIST_WORKER" not in os.environ:
    _OWN_CACHE = tempfile.mkdtemp(prefix="brdffit-tests-cache-")
    os.environ["BRDFFIT_CACHE_DIR"] = _OWN_CACHE

if os.environ["BRDFFIT_CACHE_DIR"] != "off":
    # every Python process a test starts (an example script, a sharded run, the notebook's kernel)
    # reads JAX's own variables at import: it shares the run's cache too
    os.environ.setdefault("JAX_COMPILATION_CACHE_DIR", os.environ["BRDFFIT_CACHE_DIR"])
    os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_ENTRY_SIZE_BYTES", "0")
    os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", "0.1")
    # the CLI processes evict within BRDFFIT_CACHE_MAX (brdffit/_caches.py), and JAX's eviction needs
    # every process that writes the folder to evict too: these do, with the CLI's default limit
    os.environ.setdefault("JAX_COMPILATION_CACHE_MAX_SIZE", str(2 * 1024**3 * 4 // 5))

jax.config.update("jax_enable_x64", True)
jax.config.update("jax_numpy_dtype_promotion", "strict")
if os.environ["BRDFFIT_CACHE_DIR"] != "off":
    jax.config.update("jax_compilation_cache_dir", os.environ["BRDFFIT_CACHE_DIR"])
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.1)
    jax.config.update("jax_compilation_cache_max_size", int(os.environ["JAX_COMPILATION_CACHE_MAX_SIZE"]))


def pytest_unconfigure(config):
    if _OWN_CACHE is not None:
        shutil.rmtree(_OWN_CACHE, ignore_errors=True)


import brdffit  # noqa: E402


def graded_theta_rule(scale, n_per_panel=48):
    """Composite Gauss–Legendre nodes/weights on [0, π/2], panels graded by ``scale``.

    Panel edges at scale·{0, ½, 1, 2, 4, …} resolve a lobe of width ``scale``
    (radians) at the pole as well as the rest of the hemisphere.
    """
    edges = [0.0]
    width = 0.5 * scale
    while edges[-1] + width < np.pi / 2:
        edges.append(edges[-1] + width)
        width *= 1.6
    edges.append(np.pi / 2)
    x, w = np.polynomial.legendre.leggauss(n_per_panel)
    nodes, weights = [], []
    for a, b in zip(edges[:-1], edges[1:]):
        nodes.append(0.5 * (b - a) * (x + 1) + a)
        weights.append(0.5 * (b - a) * w)
    return np.concatenate(nodes), np.concatenate(weights)


def hemisphere_rule(scale, n_phi=256, n_per_panel=48):
    """(directions (k, 3), solid-angle weights (k,)) over the upper hemisphere."""
    theta, w_theta = graded_theta_rule(scale, n_per_panel)
    phi = (np.arange(n_phi) + 0.5) * 2 * np.pi / n_phi
    t, p = np.meshgrid(theta, phi, indexing="ij")
    weights = (w_theta[:, None] * np.sin(t) * 2 * np.pi / n_phi).ravel()
    directions = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], axis=-1).reshape(-1, 3)
    return directions, weights


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)


@pytest.fixture(autouse=True)
def _no_export_folder_after_a_test():
    """A CLI command run in-process turns on the stored exports (``brdffit/_caches.py``) for the whole process:
    turn them off again, so that whether a test's programs are exported does not depend on the order of tests."""
    from brdffit import _caches

    folder = _caches._FOLDER
    yield
    _caches.enable(folder)


def random_hemisphere(rng, n, max_theta_deg=89.0):
    """Random angles (degrees) uniform in solid angle up to ``max_theta_deg``."""
    cos_min = np.cos(np.deg2rad(max_theta_deg))
    theta = np.rad2deg(np.arccos(rng.uniform(cos_min, 1.0, n)))
    return theta, rng.uniform(0, 360, n)


ALL_MODELS = brdffit.models.names()
