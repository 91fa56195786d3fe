"""The two caches that make a repeated CLI run skip work: JAX's compilation cache and stored exports.

* **Compilation cache** (``enable_compilation_cache``): JAX's persistent
  cache of compiled XLA programs, in ``$BRDFFIT_CACHE_DIR`` or
  ``~/.cache/brdffit/jax`` (``BRDFFIT_CACHE_DIR=off`` disables it).  Only the
  CLI turns it on: a library must not change its caller's JAX settings.
* **Exported solvers** (``call``): the compilation cache skips XLA
  compilation, but every new process still traces the solver (optimistix's
  LM, vmapped), which is most of a warm ``brdffit fit``.  With a folder set
  (the CLI sets it next to the compilation cache), ``call`` looks up a
  serialized ``jax.export`` module for the function, the input shapes and
  dtypes, and the source of brdffit's modules; on a miss it exports and
  stores it.  Any failure falls back to the plain jitted call.  The key
  includes a hash of brdffit's own source files, jax's version and the
  64-bit flag, so an edited model or solver never meets a stale module.

Neither cache is capped in size.  Times with and without them are on the
performance page.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable
from functools import lru_cache
from pathlib import Path

_FOLDER: Path | None = None


def cache_directory() -> Path | None:
    """The CLI's cache folder: ``$BRDFFIT_CACHE_DIR`` or ``~/.cache/brdffit/jax``; ``None`` when set to ``off``."""
    directory = os.environ.get("BRDFFIT_CACHE_DIR") or str(Path.home() / ".cache" / "brdffit" / "jax")
    return None if directory == "off" else Path(directory)


def use_compilation_cache(directory) -> None:
    """JAX's persistent compilation cache in ``directory`` and the exported solvers in ``directory/exports``."""
    import jax

    jax.config.update("jax_compilation_cache_dir", str(directory))
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.2)
    enable(Path(directory) / "exports")


def enable_compilation_cache() -> None:
    """Turn on both caches in ``cache_directory`` (the CLI only); a read-only home runs without them."""
    directory = cache_directory()
    if directory is None:
        return
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError:
        return
    use_compilation_cache(directory)


def enable(folder) -> None:
    """Store exported modules in ``folder`` (``None`` disables)."""
    global _FOLDER
    _FOLDER = None if folder is None else Path(folder)


@lru_cache(maxsize=1)
def _source_hash() -> str:
    import jax

    digest = hashlib.sha256()
    root = Path(__file__).parent
    for path in sorted(root.rglob("*.py")):
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(path.read_bytes())
    digest.update(jax.__version__.encode())
    return digest.hexdigest()[:16]


def _signature(args) -> str:
    import jax

    leaves, tree = jax.tree_util.tree_flatten(args)
    shapes = ",".join(f"{getattr(x, 'dtype', type(x).__name__)}{tuple(getattr(x, 'shape', ()))}" for x in leaves)
    return f"{tree}|{shapes}|x64={jax.config.jax_enable_x64}"


def call(function: Callable, key: str, *args):
    """``function(*args)``, through a stored ``jax.export`` module when enabled.

    ``function`` must take and return arrays only and should call jitted
    code (it is called as it is when the cache is off, so a fresh lambda
    does not retrace); ``key`` must name it uniquely among functions with
    the same source (e.g. ``layout_key`` in ``brdffit/fitting/_layout.py``).
    """
    if _FOLDER is None:
        return function(*args)
    name = hashlib.sha256(f"{key}|{_signature(args)}|{_source_hash()}".encode()).hexdigest()[:32]
    path = _FOLDER / f"{name}.jaxexport"
    try:
        import jax
        from jax import export

        from ._xla import cpu_compiler_options

        if path.exists():
            exported = export.deserialize(bytearray(path.read_bytes()))
        else:
            exported = export.export(jax.jit(function))(*args)
            _FOLDER.mkdir(parents=True, exist_ok=True)
            staging = path.with_name(f".{path.name}.{os.getpid()}")
            staging.write_bytes(exported.serialize())
            staging.replace(path)
        # compiled with brdffit's compiler options, as the traced function would be (brdffit/_xla.py)
        return jax.jit(exported.call, compiler_options=cpu_compiler_options())(*args)
    except Exception:  # an unexportable function or an unwritable folder: trace as usual
        return function(*args)
