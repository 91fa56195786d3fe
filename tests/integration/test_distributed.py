"""The multi-process path run for real: two processes, one global mesh, one ``fit_batch``.

Two processes on this machine join a local ``jax.distributed`` coordinator
(CPU devices, Gloo collectives), each with its one device; ``fit_batch``
splits the batch over the global mesh of both and gathers the result
(``brdffit/batch/_solve.py``).  It must equal the same batch fitted by one
ordinary process, the test's own.  Each of the two is a subprocess: the
distributed runtime has to start before the process's first JAX call.
"""

from __future__ import annotations

import os
import runpy
import socket
import subprocess
import sys
from pathlib import Path

import jax
import numpy as np

WORKER = Path(__file__).with_name("distributed_worker.py")


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def test_two_processes_fit_one_batch_over_the_global_mesh(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("XLA_FLAGS", "BRDFFIT_CPU_DEVICES")}
    env.update(JAX_PLATFORMS="cpu", BRDFFIT_CACHE_DIR="off")
    port = str(_free_port())
    runs = {  # the pair; the one-process reference is this process's, while they run
        label: subprocess.Popen(
            [sys.executable, str(WORKER), process, "2", port, str(tmp_path / f"{label}.npz")],
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for label, process in (("two", "0"), ("two_1", "1"))
    }
    try:
        assert len(jax.devices()) == 1
        single = runpy.run_path(str(WORKER), run_name="distributed_worker")["fitted"]()
        outputs = {label: run.communicate(timeout=300) for label, run in runs.items()}
    finally:
        for run in runs.values():
            run.kill()
    for label, run in runs.items():
        out, err = outputs[label]
        assert run.returncode == 0, err[-3000:]
        # processes, devices in all, devices of this process
        assert out.strip().splitlines()[-1].split() == ["2", "2", "1"]
    two = np.load(tmp_path / "two.npz")
    for name in ("values", "stderr", "status", "chi2"):
        np.testing.assert_allclose(two[name], getattr(single, name), rtol=1e-12, atol=0, equal_nan=True)
    assert np.all(single.status == 0)
