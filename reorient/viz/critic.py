"""The critic's reliability: the observed rate of each head's label against its predicted chance,
on held-out records (:func:`reorient.evaluation.critic_report.held_out_report`)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from matplotlib.figure import Figure

#: Panel titles of the critic's heads.
HEAD_TITLES = {"plans": "plans (a tried candidate is feasible)",
               "succeeds": "succeeds (an executed pivot stands it up)"}  # fmt: skip


def reliability_figure(report: Mapping[str, Any], fig: Figure | None = None) -> Figure:
    """One panel per head: the observed rate per bin of the predicted chance (markers sized by
    the bin's examples), the diagonal of a perfectly calibrated critic, and the AUROC and Brier
    score in the title."""
    heads = report["heads"]
    fig = fig or Figure(figsize=(4.2 * len(heads), 4.0), layout="constrained")
    axes = fig.subplots(1, len(heads), squeeze=False)[0]
    for ax, (name, m) in zip(axes, heads.items(), strict=True):
        ax.plot([0, 1], [0, 1], color="0.6", lw=1, ls="--", label="calibrated")
        bins = m["reliability"]
        if bins:
            n = max(b["n"] for b in bins)
            ax.plot([b["predicted"] for b in bins], [b["observed"] for b in bins], color="C0",
                    lw=1.2)  # fmt: skip
            ax.scatter([b["predicted"] for b in bins], [b["observed"] for b in bins],
                       s=[20 + 180 * b["n"] / n for b in bins], color="C0", zorder=3,
                       label="held-out bins")  # fmt: skip
        auc = "-" if m["auroc"] is None else f"{m['auroc']:.3f}"
        brier = "-" if m["brier"] is None else f"{m['brier']:.3f}"
        ax.set_title(f"{HEAD_TITLES.get(name, name)}\n{m['n']} examples, AUROC {auc}, "
                     f"Brier {brier}", fontsize=9)  # fmt: skip
        ax.set_xlim(0, 1)
        ax.set_ylim(-0.02, 1.02)
        ax.set_xlabel("predicted chance")
        ax.set_ylabel("observed rate")
        ax.legend(loc="upper left", fontsize=8)
    fig.suptitle(f"critic reliability, {report['split']}", fontsize=10)
    return fig


def plot_reliability(report: Mapping[str, Any], path: str | Path) -> Path:
    """Draw :func:`reliability_figure` into ``path`` (PNG)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    reliability_figure(report).savefig(path, dpi=110)
    return path


__all__ = ["plot_reliability", "reliability_figure"]
