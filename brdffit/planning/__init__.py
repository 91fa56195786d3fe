"""Where to measure next: sequential experimental design for a gonioreflectometer (``brdffit plan``).

Modules:

* ``_instrument.py``: ``Instrument`` and ``load_instrument`` (what the instrument reaches, its noise);
* ``_belief.py``: ``Belief`` from a fit, a posterior or a prior range;
* ``_plan.py``: ``plan_measurements`` and ``Plan`` (the greedy Ds-optimal design);
* ``_outputs.py``: the plan's CSV and its hemisphere plot.
"""

from ._belief import Belief, belief_from_fit, belief_from_posterior, belief_from_prior
from ._instrument import Collision, Instrument, load_instrument
from ._outputs import plot_plan, write_plan_csv
from ._plan import Plan, default_interest, plan_measurements

__all__ = [
    "Belief",
    "belief_from_fit",
    "belief_from_posterior",
    "belief_from_prior",
    "Collision",
    "Instrument",
    "load_instrument",
    "Plan",
    "default_interest",
    "plan_measurements",
    "plot_plan",
    "write_plan_csv",
]
