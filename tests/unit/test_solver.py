"""brdffit.fitting.NormalCholesky: the normal-equation solve LM uses, against lineax's and numpy's."""

import jax
import jax.numpy as jnp
import lineax as lx
import numpy as np

from brdffit.fitting import NormalCholesky


def test_normal_cholesky_matches_lineax_and_numpy_least_squares():
    rng = np.random.default_rng(0)
    jac = rng.standard_normal((64, 3))
    damping = 0.3
    residual = rng.standard_normal(64)
    with jax.enable_x64(True):
        # LM's damped system: [J; √λ I] x = [r; 0], with a pytree output as optimistix builds it
        def damped(x):
            return (jnp.asarray(jac) @ x, jnp.sqrt(damping) * x)

        structure = jax.ShapeDtypeStruct((3,), jnp.float64)
        operator = lx.FunctionLinearOperator(damped, structure)
        vector = (jnp.asarray(residual), jnp.zeros(3))
        ours = lx.linear_solve(operator, vector, NormalCholesky()).value
        theirs = lx.linear_solve(operator, vector, lx.Normal(lx.Cholesky())).value
    stacked = np.vstack([jac, np.sqrt(damping) * np.eye(3)])
    expected = np.linalg.lstsq(stacked, np.concatenate([residual, np.zeros(3)]), rcond=None)[0]
    np.testing.assert_allclose(np.asarray(ours), expected, rtol=1e-12)
    np.testing.assert_allclose(np.asarray(ours), np.asarray(theirs), rtol=1e-12)
