"""data_synth: a synthetic gonioreflectometer built on brdffit's models.

Designs (where the source and detector go), noise models, and truth-recording
CSV output.  It is built on ``brdffit``'s models and measurement type.  Of
brdffit, only the top of the pipeline imports it: ``brdffit demo`` and the
``synth`` and ``synth-images`` commands (``brdffit/demo.py`` and
``brdffit/cli/``); the library's fitting, sampling and export never do (the
import-linter contract in ``pyproject.toml`` checks this).
"""

from .designs import DESIGNS, Design, hemisphere, in_plane, make_design, random, rusinkiewicz
from .generate import synthesize, truth
from .noise import Noise

__all__ = [
    "DESIGNS",
    "Design",
    "hemisphere",
    "in_plane",
    "make_design",
    "random",
    "rusinkiewicz",
    "synthesize",
    "truth",
    "Noise",
]
