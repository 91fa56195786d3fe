"""The ``brdffit`` command line (``brdffit --help``): one module per command, no logic of its own.

``_main.py`` builds the parser and runs a command; ``_common.py`` holds what
the commands share; every other module is one command: ``add_parser`` and
``run``.
"""

from ._main import build_parser, console, main

__all__ = ["build_parser", "console", "main"]
