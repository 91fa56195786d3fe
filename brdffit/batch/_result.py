"""The result of a batched fit: ``BatchResult`` and the per-problem ``BatchStatus``."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import _html
from .._format import rounded_to
from ..models import Model


class BatchStatus(enum.IntEnum):
    """How one problem of a batch ended; ``BatchResult.status`` holds these as integers.

    ``BatchStatus(code).message`` says it in words.
    """

    CONVERGED = 0
    CONVERGED_ON_RETRY = 1
    NOT_CONVERGED = 2
    AT_BOUND = 3
    NO_DATA = 4

    @property
    def label(self) -> str:
        """The lower-case name used in JSON and reports (``"converged_on_retry"``)."""
        return self.name.lower()

    @property
    def message(self) -> str:
        return _MESSAGES[self]


_MESSAGES = {
    BatchStatus.CONVERGED: "converged (by LM's tolerance, or at the step limit by MINUIT's EDM test)",
    BatchStatus.CONVERGED_ON_RETRY: "converged when solved again from the second-best start",
    BatchStatus.NOT_CONVERGED: "not converged within max_steps, then retry_steps (nor at its minimum by the EDM test)",
    BatchStatus.AT_BOUND: "converged with a parameter held at its bound (no standard error for it)",
    BatchStatus.NO_DATA: "no usable samples (every weight zero or masked)",
}

STATUS = tuple(status.label for status in BatchStatus)  # the labels in code order (the maps' JSON uses them)
CONVERGED, RETRIED, NOT_CONVERGED, AT_BOUND, NO_DATA = BatchStatus


@dataclass(frozen=True, eq=False, kw_only=True)
class BatchResult:
    """Arrays over the batch: ``values`` and ``stderr`` (B, P) in ``names`` order, ``status`` (B,).

    ``stderr`` is NaN where a parameter is fixed, at a bound or not
    determined.  ``status`` holds ``BatchStatus`` codes.
    """

    model: Model
    loss: str
    names: tuple[str, ...]
    values: np.ndarray
    stderr: np.ndarray
    status: np.ndarray
    steps: np.ndarray
    chi2: np.ndarray
    dof: np.ndarray
    starts: np.ndarray
    statistics: dict[str, Any] = field(default_factory=dict)

    def __len__(self) -> int:
        return self.values.shape[0]

    @property
    def converged(self) -> np.ndarray:
        """(B,) bool: converged, on retry or with a parameter held at its bound."""
        return np.isin(self.status, (CONVERGED, RETRIED, AT_BOUND))

    @property
    def reduced_chi2(self) -> np.ndarray:
        """(B,) χ² over the degrees of freedom of each problem."""
        return self.chi2 / np.maximum(self.dof, 1)

    def __getitem__(self, name: str) -> np.ndarray:
        """(B,) values of parameter ``name``."""
        return self.values[:, self.names.index(name)]

    def error(self, name: str) -> np.ndarray:
        """(B,) standard errors of parameter ``name`` (NaN where fixed, at a bound or undetermined)."""
        return self.stderr[:, self.names.index(name)]

    def params(self, index: int) -> dict[str, float]:
        """Problem ``index``'s parameters as a dict."""
        return {name: float(v) for name, v in zip(self.names, self.values[index])}

    def status_counts(self) -> dict[str, int]:
        """How many problems ended with each ``BatchStatus``, by its label."""
        return {name: int(np.sum(self.status == code)) for code, name in enumerate(STATUS)}

    def _parameter_rows(self) -> list[tuple[str, str, str, str, str]]:
        """(name, median, p05, p95, median stderr) over the converged problems, rounded to that stderr."""
        ok = self.converged
        rows = []
        for k, name in enumerate(self.names):
            v = self.values[ok, k]
            e = self.stderr[ok, k]
            if not v.size:
                continue
            finite = e[np.isfinite(e)]
            error = float(np.median(finite)) if finite.size else None
            quantiles = [float(np.median(v)), float(np.quantile(v, 0.05)), float(np.quantile(v, 0.95))]
            at = rounded_to(error, *quantiles)
            rows.append((name, *(at(q) for q in quantiles), "—" if error is None else at(error)))
        return rows

    def __repr__(self) -> str:
        counts = ", ".join(f"{k} {v}" for k, v in self.status_counts().items() if v)
        return f"<BatchResult {self.model.name}: {len(self)} problems ({counts})>"

    def _repr_html_(self) -> str:
        """The notebook display: problems by status, then each parameter's median and spread."""
        counts = [(status.label, int(np.sum(self.status == status)), status.message) for status in BatchStatus]
        return _html.document(
            f"Batch fit of {self.model.name}, loss '{self.loss}': {len(self)} problems",
            _html.table(("status", "problems", "meaning"), [row for row in counts if row[1]], "Status"),
            _html.table(
                ("parameter", "median", "p05", "p95", "median stderr"),
                self._parameter_rows(),
                "Parameters over the converged problems",
            ),
        )

    def summary(self) -> str:
        """A text report: counts by status, the time, and the median and spread of every parameter."""
        s = self.statistics
        lines = [
            f"[[Batch fit]] {self.model.name}, loss '{self.loss}': {len(self)} problems of "
            f"{s.get('n_samples', '?')} samples × {self.model.channels} channel(s)"
        ]
        counts = self.status_counts()
        lines.append("    status: " + ", ".join(f"{k} {v}" for k, v in counts.items() if v))
        if s.get("seconds"):
            lines.append(
                f"    time: {s['seconds']:.2f} s ({len(self) / s['seconds']:,.0f} fits/s), "
                f"steps median {s['steps_median']:.0f}, max {s['steps_max']}"
            )
        lines.append(f"    {'parameter':<12}{'median':>12}{'p05':>12}{'p95':>12}{'median stderr':>15}")
        for row in self._parameter_rows():
            lines.append(f"    {row[0]:<12}{row[1]:>12}{row[2]:>12}{row[3]:>12}{row[4]:>15}")
        return "\n".join(lines)
