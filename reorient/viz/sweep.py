"""The figure of a one-factor sweep (:mod:`reorient.evaluation.sweep`): success with its Wilson
95% interval, and the median position error, against the factor, per grasp model and class."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from reorient.evaluation.stats import TARGETS
from reorient.viz.evaluation import KIND_MARKERS, MODE_COLORS

#: Line style per grasp model; the colour is the model's, the marker the class's.
MODE_LINES = {"rigid": "--", "slip": "-"}


def plot_sweep(result: dict[str, Any], fig: Figure | None = None) -> Figure:
    """Two panels against the swept factor: success rate (Wilson 95% interval as error bars,
    the 90% line) and median position error [mm] (the study's 2 mm target). A factor whose
    values span a ratio of 5 or more is drawn on a log axis."""
    fig = fig or Figure(figsize=(11, 4.2), layout="constrained")
    ax_s, ax_p = fig.subplots(1, 2)
    values = np.array([p["value"] for p in result["points"]], dtype=float)
    order = np.argsort(values)
    log = values.min() > 0 and values.max() / values.min() >= 5
    n_kinds = max(len(result["objects"]), 1)
    for mode in result["modes"]:
        for k, kind in enumerate(result["objects"]):
            pts = [result["points"][i]["results"].get(mode, {}).get(kind) for i in order]
            if not any(pts):
                continue
            x = values[order]
            # Spread the classes a little so their intervals do not hide each other.
            shift = (k - (n_kinds - 1) / 2) * 0.012
            xs = x * (1 + shift) if log else x + shift * (x.max() - x.min() or 1.0)
            rate = np.array([np.nan if s is None or s["success_rate"] is None
                             else 100 * s["success_rate"] for s in pts])  # fmt: skip
            lo = np.array([np.nan if s is None else 100 * s["ci95"][0] for s in pts])
            hi = np.array([np.nan if s is None else 100 * s["ci95"][1] for s in pts])
            style = {"color": MODE_COLORS.get(mode), "ls": MODE_LINES.get(mode, "-"),
                     "marker": KIND_MARKERS.get(kind, "o"), "ms": 5}  # fmt: skip
            ax_s.errorbar(xs, rate, yerr=[rate - lo, hi - rate], capsize=2, lw=1.2,
                          label=f"{mode} {kind}", **style)  # fmt: skip
            pos = np.array([np.nan if s is None or s["position_error_m_median"] is None
                            else 1e3 * s["position_error_m_median"] for s in pts])  # fmt: skip
            ax_p.plot(xs, pos, lw=1.2, **style)
    factor, unit = result["factor"], result["unit"]
    label = factor + (f" [{unit}]" if unit and unit != "x" else "")
    ax_s.axhline(100 * result.get("threshold", 0.9), color="0.5", lw=0.8, ls=":")
    ax_s.set(xlabel=label, ylabel="success [%] (95% CI)", ylim=(-3, 103),
             title=f"success against {factor}")  # fmt: skip
    ax_p.axhline(1e3 * TARGETS["position_error_m_median"], color="0.5", lw=0.8, ls=":")
    ax_p.set(xlabel=label, ylabel="median position error [mm]", yscale="log",
             title="median position error (all trials)")  # fmt: skip
    for ax in (ax_s, ax_p):
        if log:
            ax.set_xscale("log")
        ax.set_xticks(values, [f"{v:g}" for v in values])
        ax.minorticks_off() if log else None
        ax.grid(alpha=0.3)
    ax_s.legend(fontsize=7, ncol=2, loc="lower left")
    fig.suptitle(
        f"{result['trials']} scenes per value, seed {result['seed']} "
        "(the bottle is a fixed scan: size_scale leaves it unchanged)"
        if factor == "size_scale"
        else f"{result['trials']} scenes per value, seed {result['seed']}",
        fontsize=9,
    )
    return fig


def write_sweep_plot(result: dict[str, Any], path: str | Path) -> Path:
    """Draw :func:`plot_sweep` into ``path`` (PNG)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    plot_sweep(result).savefig(path, dpi=110)
    return path
