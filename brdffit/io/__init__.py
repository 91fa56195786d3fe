"""Readers and writers of measurement files (``brdffit/io/formats.py`` lists every format)."""

from .csv import MeasurementFileError, read_csv, write_csv
from .formats import FORMATS, Format, detect, read_measurements, write_measurements
from .instruments import read_instrument
from .toml import load_toml

__all__ = [
    "FORMATS",
    "Format",
    "MeasurementFileError",
    "detect",
    "load_toml",
    "read_csv",
    "read_instrument",
    "read_measurements",
    "write_csv",
    "write_measurements",
]
