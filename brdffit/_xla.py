"""XLA:CPU compiler options for brdffit's own compiled programs (never the caller's).

XLA:CPU's MLIR "fusion emitters" take longer to compile the Levenberg–Marquardt
programs of a single fit (a vmapped ``while_loop`` around optimistix's step,
with the model's forward and tangent passes) than its older loop emitters.
Compilation is most of a first fit, of ``brdffit demo`` and of the test
suite, so the single-fit programs (``brdffit.fit``, its starts, ``evaluate``)
are compiled without them.  The price is a slower warm fit, so a batch large
enough for its run time to dominate keeps XLA's defaults (``fit_batch``'s
``compile_for``; ``benchmarks/bench_batch_compile.py``), and
``BRDFFIT_XLA_DEFAULTS=1`` gives the defaults everywhere (for a long session
of many fits of one model).  ``python benchmarks/bench_compile.py`` measures
both (``docs/performance.md``).

The options are passed per program (``jax.jit(..., compiler_options=...)``),
so the caller's own JAX programs and global flags are untouched.  They are
decided at the first call, not at import, because asking for the backend
starts JAX (the CLI must set its CPU device count first), and they are dropped
when the backend is not a CPU or its XLA does not know them.
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable
from functools import lru_cache, update_wrapper
from typing import Any

CPU_COMPILER_OPTIONS: dict[str, Any] = {"xla_cpu_use_fusion_emitters": False}


def accepted_on_cpu(options: dict[str, Any], remember_as: str | None = None) -> bool:
    """Whether the backend is a CPU whose XLA compiles a program with ``options``.

    XLA refuses an option it does not know (a flag renamed or removed in another jaxlib) only when
    it compiles, so the probe compiles ``x + 1`` with them.  A probe costs a compilation: with
    ``remember_as`` the CLI's folder keeps its outcome for this jax and jaxlib
    (``brdffit._caches.remember``), and a later process reads it instead.
    """
    import jax
    import numpy as np

    from . import _caches

    if jax.default_backend() != "cpu":
        return False
    known = _caches.remembered(remember_as) if remember_as else None
    if known in ("accepted", "refused"):
        return known == "accepted"
    try:
        jax.jit(lambda x: x + 1.0, compiler_options=options).lower(np.zeros(1)).compile()
        accepted = True
    except Exception:  # noqa: BLE001 — an XLA without the option: compile as usual
        accepted = False
    if remember_as:
        _caches.remember(remember_as, "accepted" if accepted else "refused")
    return accepted


@lru_cache(maxsize=1)
def cpu_compiler_options() -> dict[str, Any] | None:
    """``CPU_COMPILER_OPTIONS`` on a CPU backend whose XLA accepts them; ``None`` otherwise."""
    if os.environ.get("BRDFFIT_XLA_DEFAULTS", "") not in ("", "0"):
        return None
    return dict(CPU_COMPILER_OPTIONS) if accepted_on_cpu(CPU_COMPILER_OPTIONS, "xla-cpu-options") else None


class _Jit:
    """``jax.jit(function, **kwargs)`` with ``cpu_compiler_options()``, built at the first call.

    XLA takes compiler options only for a top-level program: called while another function is
    traced (inside ``_screen``, say), the same function is jitted without them and inlined.
    A top-level call goes through the CLI's stored exports (``brdffit/_caches.py``) when they are
    on and the static arguments describe themselves the same way in every process (by their
    ``cache_key()``, or a repr with no object address), so a warm CLI process loads the program
    instead of tracing it.
    """

    def __init__(self, function, kwargs):
        # the name and docstring only: a wrapped function's __dict__ (jax.grad of another _Jit carries
        # that one's) would replace the attributes below
        update_wrapper(self, function, updated=())
        self._function = function
        self._kwargs = kwargs
        static = kwargs.get("static_argnums", ())
        self._static = (static,) if isinstance(static, int) else tuple(static)
        self._top = self._nested = None

    def __call__(self, *args, **kwargs):
        from . import _caches

        if _caches.enabled() and not kwargs and not _traced(args):
            key = self._export_key(args)
            if key is not None:
                static = {i: args[i] for i in self._static}
                dynamic = [a for i, a in enumerate(args) if i not in static]

                def with_static(*values):
                    rest = iter(values)
                    return self._plain(*(static[i] if i in static else next(rest) for i in range(len(args))))

                return call_stored(with_static, key, *dynamic)
        return self._plain(*args, **kwargs)

    def _plain(self, *args, **kwargs):
        import jax

        if _traced((args, kwargs)):
            if self._nested is None:
                self._nested = jax.jit(self._function, **self._kwargs)
            return self._nested(*args, **kwargs)
        if self._top is None:
            self._top = jax.jit(self._function, compiler_options=cpu_compiler_options(), **self._kwargs)
        return self._top(*args, **kwargs)

    def _export_key(self, args) -> str | None:
        """The stored export's name for this function and static arguments; ``None`` when it cannot be named.

        Only a module-level function qualifies: a closure (or a partial) may hold data that its name
        and the arguments' shapes do not describe.  A static argument is described by its
        ``cache_key()`` where it has one (``Model``, ``Layout``), else by its repr; a description
        with an object address differs between processes.
        """
        qualname = getattr(self._function, "__qualname__", None)
        if qualname is None or "<locals>" in qualname or getattr(self._function, "__closure__", None):
            return None
        described = ", ".join(_describe(args[i]) for i in self._static if i < len(args))
        if _ADDRESS.search(described):
            return None
        return f"jit|{self._function.__module__}.{qualname}|{described}"


_ADDRESS = re.compile(r" at 0x[0-9a-fA-F]+")


def _describe(value) -> str:
    """A static argument as the same text in every process: its ``cache_key()``, else its repr."""
    key = getattr(value, "cache_key", None)
    return f"{type(value).__name__}({key()})" if callable(key) else repr(value)


def call_stored(function, key: str, *args):
    """``function(*args)`` through the CLI's stored exports (``brdffit._caches.call``), compiled with
    ``cpu_compiler_options()`` as a traced brdffit program would be."""
    from . import _caches

    return _caches.call(function, key, *args, compiler_options=cpu_compiler_options)


def _traced(tree) -> bool:
    import jax

    return any(isinstance(leaf, jax.core.Tracer) for leaf in jax.tree_util.tree_leaves(tree))  # pyright: ignore[reportAttributeAccessIssue]  # jax imports jax.core


def jit(function: Callable[..., Any] | None = None, **kwargs: Any) -> Any:
    """``jax.jit`` for brdffit's programs: also usable as ``@partial(jit, static_argnums=…)``."""
    if function is None:
        return lambda f: _Jit(f, kwargs)
    return _Jit(function, kwargs)
