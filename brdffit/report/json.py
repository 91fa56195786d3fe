"""JSON output, written atomically; non-finite numbers become null."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from .._atomic import atomic_write
from .._json import json_ready


def write_json(data: Any, path, *, overwrite: bool = False, protect=()) -> Path:
    """Write ``data`` as indented JSON (strict: NaN/inf → null), atomically."""
    with atomic_write(path, overwrite=overwrite, protect=protect) as stream:
        json.dump(json_ready(data), stream, indent=2, allow_nan=False)
        stream.write("\n")
    return Path(path)
