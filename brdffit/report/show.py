"""What a measurement file holds: a text summary and a plot of its in-plane slices."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..data import Measurements
from ..io._atomic import atomic_write


def _range(values) -> str:
    return f"{np.min(values):.4g} … {np.max(values):.4g}"


def summarize(measurements: Measurements) -> str:
    """A human-readable summary: counts, angular coverage, value range, metadata."""
    m = measurements
    in_plane = m.in_plane()
    lines = [
        f"file          {m.source or '(in memory)'}",
        f"samples       {len(m)}  ({'RGB' if m.channels == 3 else 'mono'}; "
        f"{int(in_plane.sum())} in the plane of incidence)",
        f"theta_i       {_range(m.theta_i)} deg  ({len(np.unique(np.round(m.theta_i, 6)))} distinct)",
        f"phi_i         {_range(m.phi_i)} deg",
        f"theta_o       {_range(m.theta_o)} deg",
        f"phi_o         {_range(m.phi_o)} deg",
    ]
    for index, name in enumerate(m.channel_names):
        v = m.values if m.channels == 1 else m.values[:, index]
        lines.append(f"{name:<13} {_range(v)} 1/sr  (median {np.median(v):.4g}; {int(np.sum(v <= 0))} ≤ 0)")
    if m.stderr is None:
        lines.append("stderr        none (χ² will not be absolute)")
    else:
        relative = np.median(m.stderr / np.maximum(np.abs(m.values), 1e-300))
        lines.append(f"stderr        {_range(m.stderr)} 1/sr  (median relative {relative:.3g})")
    if m.weight is not None:
        lines.append(f"weight        {_range(m.weight)}  ({int(np.sum(m.weight == 0))} zero)")
    for key, value in m.metadata.items():
        text = value if isinstance(value, str) else json.dumps(value)
        lines.append(f"# {key:<11} {text if len(text) < 160 else text[:157] + '...'}")
    return "\n".join(lines)


def plot_slices(measurements: Measurements, path, *, protect=()) -> Path:
    """PNG of the data: value against signed θo for each in-plane θi (log scale).

    Without in-plane samples it plots value against the half-angle θh.
    Positive θo is the specular side.  Written atomically.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..geometry import half_angle_degrees

    m = measurements
    channel = 1 if m.channels == 3 else None  # green carries luminance
    values = m.values if channel is None else m.values[:, channel]
    error = None if m.stderr is None else (m.stderr if channel is None else m.stderr[:, channel])
    figure, axes = plt.subplots(figsize=(7.5, 4.8), dpi=110)
    in_plane = m.in_plane()
    positive = values > 0
    if in_plane.sum() >= 3:
        signed = m.signed_theta_o()
        incidences = np.unique(np.round(m.theta_i[in_plane], 6))
        colours = plt.cm.viridis(np.linspace(0.0, 0.9, len(incidences)))
        for theta, colour in zip(incidences, colours):
            pick = in_plane & positive & (np.abs(m.theta_i - theta) < 1e-6)
            order = np.argsort(signed[pick])
            x, y = signed[pick][order], values[pick][order]
            axes.plot(x, y, "-", color=colour, lw=0.8, alpha=0.7)
            if error is not None:
                axes.errorbar(
                    x,
                    y,
                    yerr=error[pick][order],
                    fmt="o",
                    ms=2.5,
                    color=colour,
                    elinewidth=0.6,
                    label=f"θi = {theta:g}°",
                )
            else:
                axes.plot(x, y, "o", ms=2.5, color=colour, label=f"θi = {theta:g}°")
            axes.axvline(theta, color=colour, lw=0.5, ls=":")
        axes.set_xlabel("signed θo (deg; + = specular side, dotted = mirror direction)")
        axes.set_title(f"{Path(m.source).name if m.source else 'measurements'}: in-plane slices")
        if len(incidences) <= 12:
            axes.legend(fontsize=8, ncol=2)
    else:
        wi, wo = m.directions()
        theta_h = half_angle_degrees(wi, wo)
        scatter = axes.scatter(theta_h[positive], values[positive], c=m.theta_i[positive], s=4, cmap="viridis")
        figure.colorbar(scatter, label="θi (deg)")
        axes.set_xlabel("half-angle θh (deg)")
        axes.set_title(f"{Path(m.source).name if m.source else 'measurements'}: value against θh")
    axes.set_yscale("log")
    axes.set_ylabel("BRDF (1/sr)" + (" — green channel" if channel is not None else ""))
    axes.grid(True, which="both", alpha=0.25)
    figure.tight_layout()
    with atomic_write(path, "wb", protect=protect) as stream:
        figure.savefig(stream, format="png")
    plt.close(figure)
    return Path(path)
