"""Real materials: NBRDF networks of measured materials, MERL ``.binary`` files and published fits.

* ``brdffit.datasets.nbrdf``: 159 measured materials (100 MERL, 51 RGL-EPFL,
  8 Nielsen) as neural BRDFs, evaluated in numpy: ``load("merl/blue-acrylic")``,
  ``names()``, and ``measure(...)``, a virtual gonioreflectometer.
* ``brdffit.datasets.merl`` (``brdffit.io.merl``): the MERL ``.binary`` format, reader
  (``read_merl``), writer (``write_merl``), lookup, and conversion to
  ``brdffit.Measurements``.
* ``brdffit.datasets.published``: the tables of Ngan 2005, Löw 2012 and
  Bagher 2012, parsed, converted to brdffit's parameters and evaluated as
  published.

Everything needed ships in ``brdffit/datasets/data/`` with its licence (see
``data/README.md``); nothing here needs h5py or the original archives.
"""

from ..io import merl  # the MERL format lives with the other file formats; kept here as before
from ..io.merl import MerlTable, read_merl, read_merl_measurements, write_merl
from . import nbrdf, published
from .nbrdf import NBRDF, load, measure, names, synthesize_material

__all__ = [
    "merl",
    "nbrdf",
    "published",
    "MerlTable",
    "read_merl",
    "read_merl_measurements",
    "write_merl",
    "NBRDF",
    "load",
    "measure",
    "names",
    "synthesize_material",
]
