"""Posterior sampling: emcee over a jitted JAX log-probability, with priors and convergence diagnostics.

The stage after a fit (this package is ``sampling`` so that the function
``brdffit.posterior`` does not shadow it).  Modules:

* ``_priors.py``: ``Prior`` and the default priors;
* ``_logprob.py``: the log-probability (likelihoods, XLA options, walker batching);
* ``_diagnostics.py``: τ, ESS, split R̂ and the convergence verdict;
* ``_sampler.py``: ``posterior``;
* ``_result.py``: ``Posterior``.
"""

from ._diagnostics import split_rhat
from ._logprob import CONSTANT_DATA_FROM, LIKELIHOODS, Target, walker_log_probability
from ._priors import Prior, default_prior, parse_prior
from ._result import Posterior
from ._sampler import posterior

__all__ = [
    "split_rhat",
    "CONSTANT_DATA_FROM",
    "LIKELIHOODS",
    "Target",
    "walker_log_probability",
    "Prior",
    "default_prior",
    "parse_prior",
    "Posterior",
    "posterior",
]
