"""A batch fitted in blocks, each saved as it finishes, so that a killed run resumes where it stopped.

``fit_in_blocks`` fits problems ``[k·B, (k+1)·B)`` for block k with
``fit_batch`` and, with a checkpoint folder, writes each finished block to
``block_KKKKK.npz`` there: written to a temporary file and renamed, so a block
file is whole or absent whatever kills the run.  ``manifest.json`` holds the
run's fingerprint (model, options, held parameters, loss, settings, and a
SHA-256 of the problems' arrays); a resumed run must match it, fits only the
blocks that have no file, and gives the same arrays as a run that was never
interrupted, because each block is fitted the same way in both.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ._problems import Problems
from ._result import AT_BOUND, BatchResult

MANIFEST = "manifest.json"
FIELDS = ("values", "stderr", "status", "steps", "chi2", "dof", "starts")
DEFAULT_BLOCK_PROBLEMS = 65_536


def problems_digest(problems: Problems) -> str:
    """SHA-256 of every array of ``problems`` (the data a checkpoint belongs to)."""
    digest = hashlib.sha256()
    for name in ("wi", "wo", "y", "factor", "offset", "slope", "n_values"):
        array = np.ascontiguousarray(getattr(problems, name))
        digest.update(f"{name}{array.shape}{array.dtype}".encode())
        digest.update(memoryview(array).cast("B"))
    return digest.hexdigest()


class BlockCheckpoint:
    """The checkpoint folder of a blocked batch fit: its manifest and one file per finished block."""

    def __init__(self, folder, fingerprint: Mapping[str, Any], *, resume: bool):
        self.folder = Path(folder)
        self.fingerprint = json.loads(json.dumps(dict(fingerprint)))  # plain JSON types, as read back
        manifest = self.folder / MANIFEST
        if manifest.exists():
            if not resume:
                raise ValueError(
                    f"{self.folder}: a checkpoint of an earlier run is there; use --resume (resume=True) to "
                    "continue it, or remove the folder"
                )
            try:
                saved = json.loads(manifest.read_text(encoding="utf-8"))
            except (OSError, ValueError) as error:
                raise ValueError(f"{manifest}: not a brdffit block checkpoint ({error})") from None
            differs = sorted(k for k in set(saved) | set(self.fingerprint) if saved.get(k) != self.fingerprint.get(k))
            if differs:
                raise ValueError(
                    f"{self.folder}: the checkpoint is of another run (it differs in {', '.join(differs)}); "
                    "remove it or give another folder"
                )
        elif resume:
            raise ValueError(f"{self.folder}: no checkpoint to resume (no {MANIFEST})")
        else:
            if self.folder.exists() and any(self.folder.iterdir()):
                raise ValueError(f"{self.folder}: exists and is not empty; give a new folder for the checkpoint")
            self.folder.mkdir(parents=True, exist_ok=True)
            _write_atomically(manifest, json.dumps(self.fingerprint, indent=2).encode())

    def path(self, block: int) -> Path:
        return self.folder / f"block_{block:05d}.npz"

    def load(self, block: int) -> dict[str, np.ndarray] | None:
        """The saved arrays of ``block``, or ``None`` when it is not done."""
        path = self.path(block)
        if not path.exists():
            return None
        try:
            with np.load(path) as saved:
                return {name: saved[name] for name in FIELDS}
        except (OSError, ValueError, KeyError) as error:
            raise ValueError(f"{path}: a damaged block file ({error}); remove it to fit the block again") from None

    def save(self, block: int, arrays: Mapping[str, np.ndarray]) -> None:
        handle, temporary = tempfile.mkstemp(prefix=f".{self.path(block).name}.", suffix=".tmp", dir=self.folder)
        try:
            with os.fdopen(handle, "wb") as stream:
                np.savez(stream, **arrays)
                stream.flush()
                os.fsync(stream.fileno())
            os.replace(temporary, self.path(block))
        except BaseException:
            Path(temporary).unlink(missing_ok=True)
            raise


def _write_atomically(path: Path, data: bytes) -> None:
    handle, temporary = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    with os.fdopen(handle, "wb") as stream:
        stream.write(data)
    os.replace(temporary, path)


def fit_in_blocks(
    problems: Problems,
    fit: Callable[[Problems], BatchResult],
    *,
    block_problems: int = DEFAULT_BLOCK_PROBLEMS,
    checkpoint=None,
    resume: bool = False,
    fingerprint: Mapping[str, Any] | None = None,
    report: Callable[[str], None] | None = None,
) -> BatchResult:
    """``fit`` (a ``fit_batch`` with its settings) over blocks of ``block_problems``; one ``BatchResult``.

    With ``checkpoint`` (a folder), every finished block is saved there and a
    run with ``resume=True`` fits only the blocks not yet saved.  ``fingerprint``
    names the settings a resumed run must share (the problems' digest is added).
    ``report`` receives a line per block.
    """
    block_problems = int(block_problems)
    if block_problems < 1:
        raise ValueError(f"block size must be ≥ 1 problem, not {block_problems}")
    started = time.perf_counter()
    total = len(problems)
    starts = list(range(0, total, block_problems))
    store = None
    if checkpoint is not None:
        prints = dict(fingerprint or {}, problems=total, block_problems=block_problems, data=problems_digest(problems))
        store = BlockCheckpoint(checkpoint, prints, resume=resume)
    elif resume:
        raise ValueError("resume needs the checkpoint folder to resume from")
    parts: list[dict[str, np.ndarray]] = []
    first: BatchResult | None = None
    resumed = 0
    for block, begin in enumerate(starts):
        saved = store.load(block) if store is not None else None
        if saved is not None:
            parts.append(saved)
            resumed += 1
            continue
        result = fit(problems.take(slice(begin, begin + block_problems)))
        first = first or result
        arrays = {name: np.asarray(getattr(result, name)) for name in FIELDS}
        if store is not None:
            store.save(block, arrays)
        parts.append(arrays)
        if report is not None:
            report(f"block {block + 1} of {len(starts)} done ({min(begin + block_problems, total):,} of {total:,})")
    if first is None:  # every block came from the checkpoint: one small fit gives the model and names
        first = fit(problems.take(slice(0, 1)))
    joined = {name: np.concatenate([part[name] for part in parts]) for name in FIELDS}
    statistics = dict(first.statistics)
    statistics.update(
        n_problems=total,
        blocks=len(starts),
        block_problems=block_problems,
        resumed_blocks=resumed,
        seconds=time.perf_counter() - started,
        steps_median=float(np.median(joined["steps"])),
        steps_max=int(np.max(joined["steps"])),
        held_at_bound=int(np.sum(joined["status"] == AT_BOUND)),
    )
    if store is not None:
        statistics["checkpoint"] = str(store.folder)
    return BatchResult(
        first.model,
        first.loss,
        first.names,
        joined["values"],
        joined["stderr"],
        joined["status"],
        joined["steps"],
        joined["chi2"],
        joined["dof"],
        joined["starts"],
        statistics,
    )
