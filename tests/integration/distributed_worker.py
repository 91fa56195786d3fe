"""One process of a ``jax.distributed`` run of ``fit_batch`` (``test_distributed.py`` starts it).

    python distributed_worker.py PROCESS_ID NUM_PROCESSES PORT OUT.npz

With NUM_PROCESSES > 1 the process joins a local coordinator on
127.0.0.1:PORT before its first JAX call, with Gloo for the CPU collectives;
process 0 writes the gathered result.  ``fitted()`` is the batch itself, which
the test also runs in its own, ordinary process for the reference.
"""

import sys

import jax
import numpy as np


def fitted():
    """The batch's ``fit_batch`` result over this process's devices (or the global mesh)."""
    import brdffit
    import data_synth

    design = data_synth.make_design("in_plane", theta_i=[20, 45], step=5.0)
    data = [
        data_synth.synthesize(
            "beckmann", {"kd": 0.1, "ks": 0.5, "sigma": sigma}, design, data_synth.Noise(relative=0.02), seed=k
        )
        for k, sigma in enumerate(np.linspace(0.05, 0.5, 12))
    ]
    return brdffit.fit_batch(data, "beckmann")


if __name__ == "__main__":
    process, count, port, out = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3], sys.argv[4]
    jax.config.update("jax_cpu_collectives_implementation", "gloo")  # CPU collectives between processes
    # before any other JAX call: the distributed runtime must precede them
    jax.distributed.initialize(f"127.0.0.1:{port}", num_processes=count, process_id=process)
    assert jax.process_count() == count and len(jax.devices()) == count, (jax.process_count(), jax.devices())
    result = fitted()
    if process == 0:
        np.savez(out, values=result.values, stderr=result.stderr, status=result.status, chi2=result.chi2)
    print(jax.process_count(), len(jax.devices()), len(jax.local_devices()))
