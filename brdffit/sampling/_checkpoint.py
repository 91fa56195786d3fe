"""Checkpoints of a growing chain, in emcee's own HDF5 format, so that a killed posterior resumes.

emcee's ``HDFBackend`` opens and closes the file at every step, which makes
a run several times slower (measured in ``CHANGELOG.md``), and HDF5 is not
safe against a process killed while it writes.  So the sampler keeps its
chain in memory and, at the end of each block of steps (``AUTO_BLOCK``,
``brdffit/sampling/_sampler.py``), the whole chain is written to a new file
in ``HDFBackend``'s layout (the group ``mcmc``: ``chain``, ``log_prob``,
``accepted``, the ``iteration`` and the random state, as
``HDFBackend.save_step`` leaves them), which then replaces the checkpoint by
an atomic rename: whenever the process dies, the checkpoint holds the chain
up to a block boundary, and ``emcee.backends.HDFBackend(FILE).get_chain()``
reads it.  A resume loads it into the sampler's memory and continues from its
last state, random state included, so the finished chain equals an
uninterrupted run with the same seed.  A ``brdffit`` group records what the
chain was sampled for, which a resume checks.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numpy as np

GROUP = "mcmc"  # emcee's default group name
FINGERPRINT = "brdffit"


def fingerprint(model_name: str, names, *, walkers: int, seed: int, likelihood: str, steps, arrays) -> dict[str, str]:
    """What a checkpoint was sampled for: a resume must match it exactly."""
    digest = hashlib.sha256()
    for array in arrays:
        a = np.ascontiguousarray(np.asarray(array, np.float64))
        digest.update(str(a.shape).encode())
        digest.update(a.tobytes())
    return {
        "model": model_name,
        "parameters": ",".join(names),
        "walkers": str(walkers),
        "seed": str(seed),
        "likelihood": likelihood,
        "steps": str(steps),
        "data": digest.hexdigest()[:32],
    }


class Checkpoint:
    """The checkpoint file of one posterior run (see the module docstring)."""

    def __init__(self, path, expected: dict[str, str], *, resume: bool, force: bool = False):
        self.path = Path(path)
        self.expected = expected
        self.saved = None
        if resume:
            if not self.path.exists():
                raise ValueError(f"{self.path}: no checkpoint to resume (run without --resume to start one)")
            found = self._read(self.path)
            wrong = {
                k: (found["fingerprint"].get(k), v) for k, v in expected.items() if found["fingerprint"].get(k) != v
            }
            if wrong:
                what = "; ".join(f"{k} {a!r}, not {b!r}" for k, (a, b) in wrong.items())
                raise ValueError(f"{self.path}: this checkpoint was written for another run ({what})")
            self.saved = found
        else:
            if self.path.exists() and not force:
                raise ValueError(f"{self.path}: checkpoint exists (--resume to continue it, --force to start over)")
            if not self.path.parent.is_dir():
                raise ValueError(f"{self.path}: directory {self.path.parent} does not exist")
        self.resumed_at = 0 if self.saved is None else int(self.saved["iteration"])

    @staticmethod
    def _read(path) -> dict:
        import emcee
        import h5py

        try:
            backend = emcee.backends.HDFBackend(str(path), name=GROUP, read_only=True)
            saved = {
                "iteration": backend.iteration,
                "chain": backend.get_chain(),
                "log_prob": backend.get_log_prob(),
                "accepted": np.asarray(backend.accepted),
                "random_state": backend.random_state,
            }
            with h5py.File(path, "r") as f:
                attributes = f[FINGERPRINT].attrs.items() if FINGERPRINT in f else ()
                saved["fingerprint"] = {k: str(v) for k, v in attributes}
        except (OSError, KeyError, AttributeError) as error:
            raise ValueError(f"{path}: not a readable checkpoint ({error})") from None
        return saved

    def restore(self, sampler):
        """Load the saved chain into ``sampler``'s memory; the state to continue from (``None`` if new)."""
        import emcee

        if self.saved is None:
            return None
        s = self.saved
        walkers, dimension = s["chain"].shape[1:]
        backend = sampler.backend
        backend.reset(walkers, dimension)
        backend.grow(s["iteration"], None)
        backend.chain[: s["iteration"]] = s["chain"]
        backend.log_prob[: s["iteration"]] = s["log_prob"]
        backend.accepted[:] = s["accepted"]
        backend.iteration = s["iteration"]
        backend.random_state = tuple(s["random_state"])
        return emcee.State(s["chain"][-1], log_prob=s["log_prob"][-1], random_state=tuple(s["random_state"]))

    def commit(self, sampler) -> None:
        """Write ``sampler``'s chain so far as the checkpoint, atomically (at a block boundary)."""
        import emcee
        import h5py

        chain, log_prob = sampler.get_chain(), sampler.get_log_prob()
        steps, walkers, dimension = chain.shape
        staging = self.path.with_name(f".{self.path.name}.{os.getpid()}.tmp")
        try:
            backend = emcee.backends.HDFBackend(str(staging), name=GROUP)
            backend.reset(walkers, dimension)
            backend.grow(steps, None)
            with h5py.File(staging, "a") as f:  # the whole block at once, as save_step leaves it step by step
                group = f[GROUP]
                group["chain"][:steps] = chain  # pyright: ignore[reportIndexIssue]  # h5py: a group
                group["log_prob"][:steps] = log_prob  # pyright: ignore[reportIndexIssue]  # h5py: a group
                group["accepted"][:] = sampler.backend.accepted  # pyright: ignore[reportIndexIssue]  # h5py: a group
                for index, value in enumerate(sampler.random_state):
                    group.attrs[f"random_state_{index}"] = value
                group.attrs["iteration"] = steps
                marks = f.require_group(FINGERPRINT)
                for key, value in self.expected.items():
                    marks.attrs[key] = value
            os.replace(staging, self.path)
        except BaseException:
            staging.unlink(missing_ok=True)
            raise
