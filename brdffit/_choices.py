"""Names and defaults the CLI shows in its options, kept free of JAX so that ``--help`` starts without it.

The residual forms (used in ``brdffit/fitting/_residuals.py``), the likelihoods
(``brdffit/sampling/_logprob.py``) and the texels per vmapped chunk of a batch
(``brdffit/batch/_solve.py``); those modules import them from here.
"""

LOSSES = ("chi2", "absolute", "relative", "log", "ngan", "low_e1", "low_e2")
LOSS_HELP = {
    "chi2": "(f − y)/stderr",
    "absolute": "f − y",
    "relative": "(f − y)/|y|",
    "log": "log(ε + f) − log(ε + y)",
    "ngan": "(f − y) cos θi √(sin θi sin θo)  [Ngan 2005 L2]",
    "low_e1": "(f − y) cos θi √sin θi  [Löw 2012 E1]",
    "low_e2": "[log(1 + f cos θi) − log(1 + y cos θi)] √sin θi  [Löw 2012 E2]",
}

LIKELIHOODS = ("gaussian", "lognormal", "student_t")

DEFAULT_CHUNK = 256
