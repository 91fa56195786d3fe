"""TOML files (configs, image stacks) with one-line errors that name the file."""

from __future__ import annotations

import tomllib
from pathlib import Path


def load_toml(path, kind: str = "config") -> dict:
    """The parsed TOML at ``path``; a missing or malformed file is a ``ValueError`` naming it."""
    try:
        with open(Path(path), "rb") as stream:
            return tomllib.load(stream)
    except FileNotFoundError:
        raise ValueError(f"{path}: no such {kind} file") from None
    except tomllib.TOMLDecodeError as error:
        raise ValueError(f"{path}: invalid TOML: {error}") from None
    except UnicodeDecodeError as error:
        raise ValueError(f"{path}: not a UTF-8 text file (byte {error.start}: {error.reason})") from None
    except IsADirectoryError:
        raise ValueError(f"{path}: is a folder, not a {kind} file") from None
    except OSError as error:
        raise ValueError(f"{path}: cannot read: {error.strerror or error}") from None
