"""Values made ready for strict JSON (``json.dumps(..., allow_nan=False)``), shared by the report and the exports."""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def json_ready(value: Any) -> Any:
    """``value`` with JSON's types only: non-finite floats become ``None``.

    Dicts keep their order with ``str`` keys, tuples and arrays become lists,
    numpy scalars become Python ``float``, ``int`` and ``bool``; anything else
    is left for ``json`` to write (or refuse).
    """
    if isinstance(value, dict):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    if isinstance(value, (np.floating, float)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.ndarray):
        return json_ready(value.tolist())
    return value
