"""Posterior sampling: emcee over a jitted JAX log-probability, with priors and convergence diagnostics.

The stage after a fit (this package is ``sampling`` so that the function
``brdffit.posterior`` does not shadow it).  Modules:

* ``_priors.py``: ``Prior`` and the default priors;
* ``_logprob.py``: the log-probability (likelihoods, XLA options, walker batching);
* ``_diagnostics.py``: τ, ESS, split R̂ and the convergence verdict;
* ``_sampler.py``: ``posterior``;
* ``_result.py``: ``Posterior``;
* ``_evidence.py``: PSIS-LOO (``loo``) and the ranking of several posteriors (``Evidence``);
* ``_stored.py``: the draws of a posterior report folder read back (``read_posterior``).
"""

from ._diagnostics import split_rhat
from ._evidence import Evidence, compare_posteriors, evidence, log_likelihood_draws, loo
from ._logprob import CONSTANT_DATA_FROM, LIKELIHOODS, Target, walker_log_probability
from ._priors import Prior, default_prior, parse_prior
from ._result import Posterior
from ._sampler import posterior
from ._stored import StoredPosterior, read_posterior

__all__ = [
    "split_rhat",
    "Evidence",
    "compare_posteriors",
    "evidence",
    "log_likelihood_draws",
    "loo",
    "CONSTANT_DATA_FROM",
    "LIKELIHOODS",
    "Target",
    "walker_log_probability",
    "Prior",
    "default_prior",
    "parse_prior",
    "Posterior",
    "posterior",
    "StoredPosterior",
    "read_posterior",
]
