"""The repository's maintenance scripts; a package so that ``lint-imports`` can import ``tools.import_privacy``."""
