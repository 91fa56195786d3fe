"""The two caches that make a repeated CLI run skip work: JAX's compilation cache and stored exports.

* **Compilation cache** (``enable_compilation_cache``): JAX's persistent
  cache of compiled XLA programs, in ``$BRDFFIT_CACHE_DIR`` or
  ``~/.cache/brdffit/jax`` (``BRDFFIT_CACHE_DIR=off`` disables it).  Only the
  CLI turns it on: a library must not change its caller's JAX settings.
* **Exported programs** (``call``): the compilation cache skips XLA
  compilation, but every new process still traces each program (optimistix's
  LM, vmapped; the model's lobes), which was most of a warm ``brdffit fit``.
  With a folder set (the CLI sets it next to the compilation cache), ``call``
  looks up a serialized ``jax.export`` module for the function, the input
  shapes and dtypes, and the source of brdffit's modules; on a miss it exports
  and stores it.  The solver's calls name their key (``brdffit/fitting/_single.py``),
  and every other top-level call of a function jitted by ``brdffit._xla.jit``
  goes through it when its static arguments have a stable repr.  A module
  loaded once is kept for the rest of the process.  Any failure falls back to
  the plain jitted call.  The key includes a hash of brdffit's own source
  files, jax's version and the 64-bit flag, so an edited model or solver never
  meets a stale module.
* **Facts** (``remember``, ``remembered``): small results worth keeping per
  jax and jaxlib version, such as whether XLA:CPU accepts brdffit's compiler
  options (``brdffit/_xla.py``), which takes a compilation to find out.

Together they hold at most ``$BRDFFIT_CACHE_MAX`` (default 2 GiB; ``500M``,
``4G`` or a number of bytes; ``unlimited``): four fifths for JAX's cache,
which evicts its least recently used programs itself
(``jax_compilation_cache_max_size``, with file locks that several processes
share), one fifth for the stored exports, evicted here by last use.  Times
with and without the caches are on the performance page.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable
from functools import lru_cache
from pathlib import Path

from ._compat import adopt_jax_cache_entries

_FOLDER: Path | None = None
_FOLDER_MAX: int | None = None  # bytes the stored exports may take (None: no limit)
_LOADED: dict[tuple[Path, str], Callable] = {}  # (folder, module name) → its jitted call, in this process
DEFAULT_CACHE_MAX = 2 * 1024**3
_UNITS = {"": 1, "K": 1024, "M": 1024**2, "G": 1024**3, "T": 1024**4}


def cache_directory() -> Path | None:
    """The CLI's cache folder: ``$BRDFFIT_CACHE_DIR`` or ``~/.cache/brdffit/jax``; ``None`` when set to ``off``."""
    directory = os.environ.get("BRDFFIT_CACHE_DIR") or str(Path.home() / ".cache" / "brdffit" / "jax")
    return None if directory == "off" else Path(directory)


def cache_limit() -> int | None:
    """``$BRDFFIT_CACHE_MAX`` in bytes (default ``DEFAULT_CACHE_MAX``; ``None`` for ``unlimited``)."""
    text = os.environ.get("BRDFFIT_CACHE_MAX", "").strip().upper().removesuffix("B").removesuffix("I")
    if not text:
        return DEFAULT_CACHE_MAX
    if text in ("UNLIMITED", "NONE", "-1"):
        return None
    unit = text[-1] if text[-1] in "KMGT" else ""
    number = text[:-1] if unit else text
    try:
        size = float(number) * _UNITS[unit]
    except ValueError:
        size = -1.0
    if not size > 0:
        raise ValueError(
            f"BRDFFIT_CACHE_MAX={os.environ['BRDFFIT_CACHE_MAX']!r}: expected a size such as 500M, 4G or unlimited"
        )
    return int(size)


def use_compilation_cache(directory) -> None:
    """JAX's persistent compilation cache in ``directory`` and the exported programs in ``directory/exports``,
    within ``cache_limit()`` together."""
    import jax

    global _FOLDER_MAX
    limit = cache_limit()
    jax.config.update("jax_compilation_cache_dir", str(directory))
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.2)
    jax.config.update("jax_compilation_cache_max_size", -1 if limit is None else limit * 4 // 5)
    if limit is not None:
        adopt_jax_cache_entries(directory)
    enable(Path(directory) / "exports")
    _FOLDER_MAX = None if limit is None else limit // 5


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
    return f"{tree}|{shapes}|x64={jax.config.jax_enable_x64}"  # pyright: ignore[reportAttributeAccessIssue]  # jax's Config declares no flags


def call(function: Callable, key: str, *args, compiler_options: Callable[[], dict | None] = dict):
    """``function(*args)``, through a stored ``jax.export`` module when enabled.

    ``function`` must take and return arrays only and should call jitted
    code (it is called as it is when the cache is off, so a fresh lambda
    does not retrace); ``key`` must name it uniquely among functions with
    the same source (e.g. from ``Layout.cache_key`` in ``brdffit/fitting/_layout.py``).
    ``compiler_options`` gives the XLA options the module is compiled with
    (``brdffit._xla.call_stored`` passes brdffit's).
    """
    if _FOLDER is None:
        return function(*args)
    name = hashlib.sha256(f"{key}|{_signature(args)}|{_source_hash()}".encode()).hexdigest()[:32]
    loaded = _LOADED.get((_FOLDER, name))
    if loaded is not None:
        return loaded(*args)
    path = _FOLDER / f"{name}.jaxexport"
    try:
        import jax
        from jax import export

        if path.exists():
            exported = export.deserialize(bytearray(path.read_bytes()))
            os.utime(path)  # its last use, for the eviction below
        else:
            exported = export.export(jax.jit(function))(*args)
            _write_atomically(path, exported.serialize())
            _evict(_FOLDER, _FOLDER_MAX, keep=path)
        # compiled with the options the traced function would have (brdffit/_xla.py gives brdffit's)
        loaded = jax.jit(exported.call, compiler_options=compiler_options() or None)
        out = loaded(*args)
    except Exception:  # an unexportable function or an unwritable folder: trace as usual
        return function(*args)
    _LOADED[(_FOLDER, name)] = loaded  # a later call in this process neither reads nor lowers it again
    return out


def remembered(name: str) -> str | None:
    """A small fact stored by ``remember`` under ``name`` for this jax and jaxlib; ``None`` if unknown or off."""
    if _FOLDER is None:
        return None
    try:
        return (_FOLDER / _fact_file(name)).read_text(encoding="utf-8")
    except OSError:
        return None


def remember(name: str, value: str) -> None:
    """Store ``value`` for ``remembered`` (atomically; an unwritable folder only forgets it)."""
    if _FOLDER is None:
        return
    path = _FOLDER / _fact_file(name)
    try:
        _write_atomically(path, value.encode("utf-8"))
    except OSError:
        return


def _write_atomically(path: Path, data: bytes | bytearray) -> None:
    """``data`` into ``path`` through a staging file renamed into place: a reader never sees half a file."""
    # imported here: tempfile and shutil are not otherwise loaded by ``brdffit --help``
    from ._atomic import atomic_write

    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_write(path, "wb") as stream:
        stream.write(data)


def _fact_file(name: str) -> str:
    import jax
    import jaxlib

    return f"{name}-jax{jax.__version__}-jaxlib{getattr(jaxlib, '__version__', '')}.txt"


def enabled() -> bool:
    """Whether ``call`` stores and loads exported modules (a folder is set)."""
    return _FOLDER is not None


def _evict(folder: Path, limit: int | None, keep: Path) -> None:
    """Delete the least recently used stored exports until ``folder`` holds at most ``limit`` bytes.

    Another process may delete the same file first, or be reading one: both are harmless (a reader
    holds its bytes, and a missing file is traced again).
    """
    if limit is None:
        return
    entries = []
    for entry in folder.glob("*.jaxexport"):
        try:
            stat = entry.stat()
        except OSError:
            continue
        entries.append((stat.st_mtime_ns, stat.st_size, entry))
    total = sum(size for _, size, _ in entries)
    for _, size, entry in sorted(entries):
        if total <= limit:
            break
        if entry == keep:
            continue
        entry.unlink(missing_ok=True)
        total -= size
