"""Figures of robustness studies: a one-factor sweep (:mod:`reorient.evaluation.sweep`), success
with its Wilson 95% interval and the median position error against the factor, per grasp model
and class; and a randomised study's success against each drawn factor."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from reorient.evaluation.stats import TARGETS, wilson_interval
from reorient.planning.pivot import PIVOT_MODES
from reorient.rollout.judge import EXCLUDED_LABELS
from reorient.sim.physics import FACTOR_UNITS
from reorient.viz.evaluation import KIND_COLORS, KIND_MARKERS, MODE_COLORS

#: Line style per grasp model where both share a panel.
MODE_LINES = {"rigid": "--", "slip": "-"}
#: Colour per object class.


def _curves(result: dict[str, Any], mode: str, kind: str) -> dict[str, np.ndarray] | None:
    """One class's curve of a sweep, values sorted: ``x``, success ``rate``, its interval ``lo``
    and ``hi`` [%], median position error ``pos`` [mm] (nan where missing); None if the sweep
    holds no result for that mode and class."""
    values = np.array([p["value"] for p in result["points"]], dtype=float)
    order = np.argsort(values)
    pts = [result["points"][i]["results"].get(mode, {}).get(kind) for i in order]
    if not any(pts):
        return None

    def col(get: Any) -> np.ndarray:
        return np.array([np.nan if s is None or get(s) is None else get(s) for s in pts], float)

    return {
        "x": values[order],
        "rate": 100 * col(lambda s: s["success_rate"]),
        "lo": 100 * col(lambda s: s["ci95"][0]),
        "hi": 100 * col(lambda s: s["ci95"][1]),
        "pos": 1e3 * col(lambda s: s["position_error_m_median"]),
    }


def plot_sweep(result: dict[str, Any], fig: Figure | None = None) -> Figure:
    """Success rate against the swept factor, one panel per grasp model (Wilson 95% intervals as
    error bars, the 90% line), and the median position error [mm] of both (the study's 2 mm
    target dotted). A factor whose values span a ratio of 5 or more is drawn on a log axis."""
    modes = [m for m in PIVOT_MODES if m in result["modes"]]
    fig = fig or Figure(figsize=(4.0 * (len(modes) + 1), 3.8), layout="constrained")
    axes = fig.subplots(1, len(modes) + 1, squeeze=False)[0]
    ax_p = axes[-1]
    x = np.sort(np.array([p["value"] for p in result["points"]], dtype=float))
    log = bool(x.min() > 0 and x.max() / x.min() >= 5)
    kinds = list(result["objects"])
    for col, mode in enumerate(modes):
        ax = axes[col]
        for k, kind in enumerate(kinds):
            c = _curves(result, mode, kind)
            if c is None:
                continue
            # Spread the classes a little so that their intervals do not hide each other.
            shift = (k - (len(kinds) - 1) / 2) * 0.015
            xs = x * (1 + 2 * shift) if log else x + shift * (np.ptp(x) or 1.0)
            style = {"color": KIND_COLORS.get(kind), "marker": KIND_MARKERS.get(kind, "o"),
                     "ms": 5, "lw": 1.3}  # fmt: skip
            ax.errorbar(xs, c["rate"], yerr=[c["rate"] - c["lo"], c["hi"] - c["rate"]], capsize=2,
                        label=kind, **style)  # fmt: skip
            ax_p.plot(x, c["pos"], ls=MODE_LINES.get(mode, "-"), label=f"{mode} {kind}", **style)
        ax.axhline(100 * result.get("threshold", 0.9), color="0.5", lw=0.8, ls=":")
        ax.set(ylim=(-3, 103), ylabel="success [%] (95% CI)" if col == 0 else None,
               title=f"{mode}: success")  # fmt: skip
        ax.legend(fontsize=7, loc="lower left")
    ax_p.axhline(1e3 * TARGETS["position_error_m_median"], color="0.5", lw=0.8, ls=":")
    ax_p.set(ylabel="median position error [mm]", yscale="log", title="position error")
    ax_p.legend(fontsize=6, ncol=2)
    factor, unit = result["factor"], result["unit"]
    label = factor + (f" [{unit}]" if unit and unit != "x" else "")
    for ax in axes:
        if log:
            ax.set_xscale("log")
            ax.minorticks_off()
        ax.set_xticks(x, [f"{v:g}" for v in x])
        ax.set_xlabel(label)
        ax.grid(alpha=0.3)
    note = " (the bottle is a fixed scan: size_scale leaves it unchanged)"
    fig.suptitle(f"{result['trials']} scenes per value, seed {result['seed']}"
                 + (note if factor == "size_scale" else ""), fontsize=9)  # fmt: skip
    return fig


def write_sweep_plot(result: dict[str, Any], path: str | Path) -> Path:
    """Draw :func:`plot_sweep` into ``path`` (PNG)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    plot_sweep(result).savefig(path, dpi=110)
    return path


def plot_success_by_factor(
    rows: Sequence[Mapping[str, Any]],
    factors: Sequence[str],
    bins: int = 4,
    fig: Figure | None = None,
) -> Figure:
    """Success against each randomised factor's drawn value in a randomised study: the trials of
    each grasp model split into ``bins`` equal-count bins of ``rand_<factor>``, all classes
    pooled, with Wilson 95% intervals at each bin's median value. A flat curve means the factor
    does not decide success over its drawn range."""
    trials = [r for r in rows if r.get("failure") not in EXCLUDED_LABELS]
    n = len(factors)
    cols = min(n, 4)
    fig = fig or Figure(figsize=(3.2 * cols, 2.7 * ((n + cols - 1) // cols)), layout="constrained")
    axes = np.atleast_1d(fig.subplots((n + cols - 1) // cols, cols, squeeze=False)).ravel()
    for ax, factor in zip(axes, factors, strict=False):
        for mode in PIVOT_MODES:
            mine = [r for r in trials if r["mode"] == mode and r.get(f"rand_{factor}") is not None]
            if not mine:
                continue
            x = np.array([r[f"rand_{factor}"] for r in mine], dtype=float)
            ok = np.array([bool(r["success"]) for r in mine])
            edges = np.quantile(x, np.linspace(0.0, 1.0, bins + 1))
            which = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, bins - 1)
            xs, rate, lo, hi = [], [], [], []
            for b in range(bins):
                sel = which == b
                if not sel.any():
                    continue
                k, m = int(ok[sel].sum()), int(sel.sum())
                w = wilson_interval(k, m)
                xs.append(float(np.median(x[sel])))
                rate.append(100 * k / m)
                lo.append(100 * w[0])
                hi.append(100 * w[1])
            r_ = np.array(rate)
            ax.errorbar(xs, r_, yerr=[r_ - np.array(lo), np.array(hi) - r_], capsize=2,
                        color=MODE_COLORS.get(mode), ls=MODE_LINES.get(mode, "-"), marker="o",
                        ms=4, lw=1.2, label=mode)  # fmt: skip
        unit = FACTOR_UNITS.get(factor, "")
        ax.set(xlabel=factor + (f" [{unit}]" if unit and unit != "x" else ""),
               ylim=(-3, 103))  # fmt: skip
        ax.axhline(90, color="0.5", lw=0.8, ls=":")
        ax.grid(alpha=0.3)
    for ax in axes[n:]:
        ax.set_visible(False)
    axes[0].set_ylabel("success [%] (95% CI)")
    axes[0].legend(fontsize=7)
    return fig


def plot_sweep_overview(results: Sequence[dict[str, Any]], fig: Figure | None = None) -> Figure:
    """Several sweeps side by side: one column per factor, one row per grasp model, success
    against the factor per class with Wilson 95% intervals (the README's figure)."""
    modes = [m for m in PIVOT_MODES if any(m in r["modes"] for r in results)]
    fig = fig or Figure(figsize=(3.1 * len(results), 2.5 * len(modes)), layout="constrained")
    axes = fig.subplots(len(modes), len(results), squeeze=False, sharey=True)
    for col, result in enumerate(results):
        x = np.sort(np.array([p["value"] for p in result["points"]], dtype=float))
        log = bool(x.min() > 0 and x.max() / x.min() >= 5)
        for row, mode in enumerate(modes):
            ax = axes[row, col]
            for kind in result["objects"]:
                c = _curves(result, mode, kind)
                if c is None:
                    continue
                rate = c["rate"]
                ax.errorbar(x, rate, yerr=[rate - c["lo"], c["hi"] - rate], capsize=2, lw=1.2, ms=4,
                            color=KIND_COLORS.get(kind), marker=KIND_MARKERS.get(kind, "o"),
                            label=kind)  # fmt: skip
            ax.axhline(100 * result.get("threshold", 0.9), color="0.5", lw=0.8, ls=":")
            if log:
                ax.set_xscale("log")
                ax.minorticks_off()
            ax.set_xticks(x, [f"{v:g}" for v in x], fontsize=7)
            ax.set_ylim(-3, 103)
            ax.grid(alpha=0.3)
            if col == 0:
                ax.set_ylabel(f"{mode}: success [%]")
            if row == len(modes) - 1:
                unit = result["unit"]
                ax.set_xlabel(result["factor"] + (f" [{unit}]" if unit and unit != "x" else ""))
    axes[0, 0].legend(fontsize=7, loc="lower left")
    return fig
