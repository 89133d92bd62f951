"""Figures of a success-rate evaluation, drawn from its ``trials.jsonl`` rows and summary.

:func:`write_plots` is called by :func:`reorient.evaluation.runner.evaluate` and writes
``DIR/plots/{success,errors,failure_map,radial_angle}.png``; the notebook calls the same
functions. They use :class:`matplotlib.figure.Figure` directly (no pyplot state), so worker
processes and headless machines draw them without a display; in Jupyter, once pyplot is imported
(it installs the inline backend), a returned figure shows as an image.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Polygon

from reorient.evaluation.compare import is_plannable
from reorient.evaluation.stats import TARGETS, wilson_interval
from reorient.geometry.objects import ALL_KINDS, YCB_KINDS, upright_axes
from reorient.geometry.objects import upright_either_way as either_way
from reorient.planning.pivot import PIVOT_MODES
from reorient.rollout.judge import EXCLUDED_LABELS, UPRIGHT_TOL_DEG
from reorient.sim.sampling import REGION_HEADING_DEG, REGION_RADIUS

#: One colour per grasp model.
#: Colours of the two grasp models in every figure.
MODE_COLORS = {"rigid": "tab:blue", "slip": "tab:orange"}
#: One marker per object class.
KIND_MARKERS = {
    "cuboid": "s",
    "cylinder": "o",
    "bottle": "^",
    **dict(zip(YCB_KINDS, "DvP*Xph", strict=False)),
}
#: The full study's targets for the median final errors (from :data:`TARGETS`).
MEDIAN_TARGETS = {
    k: TARGETS[f"{k}_median"] for k in ("tilt_deg", "position_error_m", "yaw_error_deg")
}
#: Errors below this are drawn at it on the log axes (exact zeros have no logarithm).
ERROR_FLOOR = {"tilt_deg": 1e-3, "position_error_m": 1e-5, "yaw_error_deg": 1e-3}


def trials_only(rows: Sequence[Mapping[str, Any]]) -> list[Mapping[str, Any]]:
    """The rows that are trials: without those labelled with one of
    :data:`reorient.rollout.judge.EXCLUDED_LABELS` (objects already upright)."""
    return [r for r in rows if r.get("failure") not in EXCLUDED_LABELS]


def _modes(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    return [m for m in PIVOT_MODES if any(r["mode"] == m for r in rows)]


def _kinds(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    return [k for k in ALL_KINDS if any(r["object"] == k for r in rows)]


def plot_success(summary: dict[str, Any], fig: Figure | None = None) -> Figure:
    """Binary success rate per object class and grasp model, with Wilson 95% intervals, and the
    study's score (mean / 100) beside each as a hollow bar.

    Args:
        summary: As written to ``summary.json``.
        fig: Draw into this figure (a new one if None).
    """
    fig = fig or Figure(figsize=(7.5, 3.8), layout="constrained")
    ax = fig.add_subplot()
    modes = [m for m in PIVOT_MODES if m in summary]
    kinds = [k for k in ALL_KINDS if any(k in summary[m] for m in modes)]
    width = 0.8 / max(1, len(modes))
    for j, mode in enumerate(modes):
        x = np.arange(len(kinds)) + (j - 0.5 * (len(modes) - 1)) * width
        stats = [summary[mode].get(k) for k in kinds]
        rate = np.array([s["success_rate"] if s else np.nan for s in stats])
        lo = np.array([s["ci95"][0] if s else np.nan for s in stats])
        hi = np.array([s["ci95"][1] if s else np.nan for s in stats])
        score = np.array([s["seed_score_mean"] / 100 if s else np.nan for s in stats])
        color = MODE_COLORS.get(mode, "0.5")
        ax.bar(x - width / 4, rate, width / 2, color=color, label=f"{mode}: binary success")
        ax.errorbar(
            x - width / 4,
            rate,
            yerr=[rate - lo, hi - rate],
            fmt="none",
            ecolor="k",
            capsize=3,
            lw=1,
        )
        ax.bar(
            x + width / 4,
            score,
            width / 2,
            facecolor="none",
            edgecolor=color,
            hatch="//",
            label=f"{mode}: study score / 100",
        )
        for xi, s in zip(x, stats, strict=True):
            if s:
                ax.text(
                    xi - width / 4,
                    0.02,
                    f"{s['successes']}/{s['trials']}",
                    rotation=90,
                    ha="center",
                    va="bottom",
                    fontsize=7,
                    color="w",
                )
    ax.set_xticks(np.arange(len(kinds)), kinds)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("success rate")
    ax.set_title("Success per class (bars: 95% Wilson interval) and the study's score")
    ax.legend(fontsize=7, loc="lower right", ncols=max(1, len(modes)))
    ax.grid(axis="y", alpha=0.3)
    return fig


def executed(rows: Sequence[Mapping[str, Any]]) -> list[Mapping[str, Any]]:
    """The rows of trials whose pivot was planned and executed (not a planning failure)."""
    return [r for r in rows if is_plannable(r)]


def plot_errors(rows: Sequence[Mapping[str, Any]], fig: Figure | None = None) -> Figure:
    """Cumulative distributions of the final tilt, position and yaw errors, per class and mode,
    over the trials that were executed (an object never touched has no error worth plotting).

    Args:
        rows: ``trials.jsonl`` rows.
        fig: Draw into this figure (a new one if None).
    """
    rows = trials_only(rows)
    fig = fig or Figure(figsize=(11, 3.6), layout="constrained")
    axes = fig.subplots(1, 3)
    panels = [
        ("tilt_deg", 1.0, "final tilt [deg]"),
        ("position_error_m", 1e3, "position error [mm]"),
        ("yaw_error_deg", 1.0, "yaw error [deg]"),
    ]
    styles = {"cuboid": "-", "cylinder": "--", "bottle": ":"}  # the scans: dash-dot
    done = executed(rows)
    for ax, (key, scale, label) in zip(axes, panels, strict=True):
        for mode in _modes(done):
            for kind in _kinds(done):
                vals = [
                    r[key]
                    for r in done
                    if r["mode"] == mode and r["object"] == kind and r.get(key) is not None
                ]
                if not vals:
                    continue
                v = np.sort(np.maximum(np.asarray(vals, dtype=float), ERROR_FLOOR[key])) * scale
                ax.step(
                    v,
                    np.arange(1, len(v) + 1) / len(v),
                    where="post",
                    ls=styles.get(kind, "-."),
                    color=MODE_COLORS.get(mode, "0.5"),
                    label=f"{mode} {kind} ({len(v)})",
                )
        ax.axvline(scale * MEDIAN_TARGETS[key], color="k", ls="-.", lw=0.8)
        ax.axhline(0.5, color="k", lw=0.5, alpha=0.4)
        ax.text(scale * MEDIAN_TARGETS[key], 0.52, " median target", fontsize=7)
        if key == "tilt_deg":
            ax.axvline(UPRIGHT_TOL_DEG, color="r", lw=0.8, alpha=0.6)
            ax.text(UPRIGHT_TOL_DEG, 0.02, " upright limit", color="r", fontsize=7, rotation=90)
        ax.set_xscale("log")
        ax.set_xlabel(label)
        ax.set_ylim(0, 1.02)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("fraction of executed trials")
    axes[-1].legend(fontsize=7, loc="lower right")
    fig.suptitle(
        "Final pose errors against the planned pose, over executed trials (values below "
        "the floor drawn at it)",
        fontsize=9,
    )
    return fig


def plot_failure_map(rows: Sequence[Mapping[str, Any]], fig: Figure | None = None) -> Figure:
    """Where on the table and at which heading trials fail, one column per grasp model.

    Top row: initial object positions seen from above (robot base at the origin, x away from it),
    successes in grey, failures coloured by reason, marker by class. Bottom row: the initial
    heading of the object's up axis in the table plane, as polar histograms of all trials and of
    the failures.

    Args:
        rows: ``trials.jsonl`` rows with ``initial_x_m``, ``initial_y_m``, ``initial_heading_deg``.
        fig: Draw into this figure (a new one if None).
    """
    rows = trials_only(rows)
    modes = _modes(rows)
    fig = fig or Figure(figsize=(4.6 * len(modes), 8.4), layout="constrained")
    reasons = sorted({r["failure"] for r in rows if not r["success"]})
    cmap = {f: c for f, c in zip(reasons, _palette(len(reasons)), strict=True)}
    for j, mode in enumerate(modes):
        sel = [r for r in rows if r["mode"] == mode and r.get("initial_x_m") is not None]
        ax = fig.add_subplot(2, len(modes), j + 1)
        ax.add_patch(_region_patch())
        ax.plot(0, 0, "k+", ms=10)
        for kind in _kinds(sel):
            ok = [r for r in sel if r["object"] == kind and r["success"]]
            ax.scatter(
                [r["initial_y_m"] for r in ok],
                [r["initial_x_m"] for r in ok],
                s=12,
                marker=KIND_MARKERS[kind],
                color="0.75",
                label=f"{kind} success",
            )
            for reason in reasons:
                bad = [
                    r
                    for r in sel
                    if r["object"] == kind and not r["success"] and r["failure"] == reason
                ]
                if bad:
                    ax.scatter(
                        [r["initial_y_m"] for r in bad],
                        [r["initial_x_m"] for r in bad],
                        s=22,
                        marker=KIND_MARKERS[kind],
                        color=cmap[reason],
                        edgecolor="k",
                        lw=0.3,
                        label=f"{kind} {reason}",
                    )
        ax.set_aspect("equal")
        ax.invert_xaxis()  # seen from behind the robot: +y to the left
        ax.set_xlabel("y [m]")
        ax.set_ylabel("x [m] (away from the base)")
        n_fail = sum(not r["success"] for r in sel)
        ax.set_title(f"{mode}: {n_fail} of {len(sel)} trials failed", fontsize=9)
        ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.0, 1.0))
        pax = fig.add_subplot(2, len(modes), len(modes) + j + 1, projection="polar")
        bins = np.linspace(-np.pi, np.pi, 13)
        heading = np.radians([r["initial_heading_deg"] for r in sel])
        failed = np.radians([r["initial_heading_deg"] for r in sel if not r["success"]])
        for vals, kw in (
            (heading, {"color": "0.8", "label": "all"}),
            (failed, {"color": "tab:red", "label": "failed"}),
        ):
            counts, _ = np.histogram(vals, bins)
            pax.bar(
                bins[:-1],
                counts,
                width=np.diff(bins),
                align="edge",
                alpha=0.8,
                edgecolor="k",
                lw=0.3,
                **kw,  # type: ignore[arg-type]
            )
        pax.set_theta_zero_location("N")  # type: ignore[attr-defined]  # 0 deg (+x) at the top
        pax.set_title(f"{mode}: heading of the up axis in the world (0: +x)", fontsize=9)
        pax.legend(fontsize=7, loc="lower left", bbox_to_anchor=(-0.15, -0.15))
    return fig


def radial_angle_deg(row: Mapping[str, Any]) -> float:
    """Angle between an object's initial up axis and the horizontal direction from the robot base
    to the object [deg], from a ``trials.jsonl`` row.

    0 means the up axis points straight away from the base, 90 across. An object upright either
    way up (a cuboid, a cylinder: :func:`upright_either_way`) has its angle folded into [0, 90];
    one upright one way only (the bottle and the other scans, cap or opening up) is in [0, 180]
    (180: its up axis points at the base).
    """
    azimuth = np.degrees(np.arctan2(row["initial_y_m"], row["initial_x_m"]))
    rel = abs((row["initial_heading_deg"] - azimuth + 180.0) % 360.0 - 180.0)
    return float(min(rel, 180.0 - rel) if upright_either_way(row["object"]) else rel)


def upright_either_way(kind: str) -> bool:
    """Whether an object of ``kind`` is upright with its up axis either way up (the upright axes
    of :func:`reorient.geometry.objects.upright_axes` come in opposite pairs)."""
    return either_way(upright_axes(kind, np.ones(3)))


def plot_success_by_radial_angle(
    rows: Sequence[Mapping[str, Any]], fig: Figure | None = None, bin_deg: float = 15.0
) -> Figure:
    """Success rate against the angle between the object's up axis and the radial direction from
    the base (:func:`radial_angle_deg`), per class, one panel per grasp model, with Wilson 95%
    intervals per bin.

    Args:
        rows: ``trials.jsonl`` rows with the initial pose keys.
        fig: Draw into this figure (a new one if None).
        bin_deg: Bin width [deg].
    """
    rows = trials_only(rows)

    modes = _modes(rows)
    fig = fig or Figure(figsize=(5.2 * len(modes), 3.6), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(modes), sharey=True))
    colors = KIND_COLORS
    for ax, mode in zip(axes, modes, strict=True):
        for kind in _kinds(rows):
            sel = [r for r in rows if r["mode"] == mode and r["object"] == kind
                   and r.get("initial_x_m") is not None]  # fmt: skip
            if not sel:
                continue
            angle = np.array([radial_angle_deg(r) for r in sel])
            ok = np.array([bool(r["success"]) for r in sel])
            top = 90.0 if upright_either_way(kind) else 180.0
            edges = np.arange(0.0, top + bin_deg, bin_deg)
            idx = np.clip(np.digitize(angle, edges) - 1, 0, len(edges) - 2)
            centre, rate, lo, hi = [], [], [], []
            for b in range(len(edges) - 1):
                n, k = int(np.sum(idx == b)), int(np.sum(ok[idx == b]))
                if n:
                    interval = wilson_interval(k, n)
                    centre.append(0.5 * (edges[b] + edges[b + 1]))
                    rate.append(k / n)
                    lo.append(max(0.0, k / n - interval[0]))
                    hi.append(max(0.0, interval[1] - k / n))
            ax.errorbar(centre, rate, yerr=[lo, hi], marker=KIND_MARKERS[kind], ms=4, capsize=2,
                        color=colors[kind], label=f"{kind} ({len(sel)})")  # fmt: skip
        ax.set_xlabel("angle of the up axis from the radial direction [deg]")
        ax.set_title(f"{mode}", fontsize=9)
        ax.set_xticks(np.arange(0, 181, 30))
        ax.set_ylim(-0.03, 1.05)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("success rate")
    axes[-1].legend(fontsize=7, loc="lower right")
    fig.suptitle("Success against how the object lies relative to the base (0: up axis pointing "
                 "away from the base; bottle: 180 = cap toward the base)", fontsize=9)  # fmt: skip
    return fig


def _binned(
    values: np.ndarray, ok: np.ndarray, edges: np.ndarray
) -> tuple[list[float], list[float], list[float], list[float], list[int]]:
    """Per bin of ``values``: centre, success rate, and the rate's distance to the lower and
    upper end of its Wilson 95% interval, and the count (empty bins left out)."""
    idx = np.clip(np.digitize(values, edges) - 1, 0, len(edges) - 2)
    centre, rate, lo, hi, count = [], [], [], [], []
    for b in range(len(edges) - 1):
        n, k = int(np.sum(idx == b)), int(np.sum(ok[idx == b]))
        if n:
            interval = wilson_interval(k, n)
            centre.append(0.5 * (edges[b] + edges[b + 1]))
            rate.append(k / n)
            lo.append(max(0.0, k / n - interval[0]))
            hi.append(max(0.0, interval[1] - k / n))
            count.append(n)
    return centre, rate, lo, hi, count


#: Colours of the object classes in the success-by figures.
SCAN_COLORS = (
    "tab:green",
    "tab:purple",
    "tab:brown",
    "tab:pink",
    "tab:gray",
    "tab:olive",
    "tab:cyan",
)
KIND_COLORS = {
    "cuboid": "tab:red",
    "cylinder": "tab:blue",
    "bottle": "goldenrod",
    **dict(zip(YCB_KINDS, SCAN_COLORS, strict=False)),
}


def distance_m(row: Mapping[str, Any]) -> float:
    """Distance of the object's initial centre from the robot base in the table plane [m]."""
    return float(np.hypot(row["initial_x_m"], row["initial_y_m"]))


def position_heading_deg(row: Mapping[str, Any]) -> float:
    """Heading of the object's initial centre seen from the base, from +x [deg]."""
    return float(np.degrees(np.arctan2(row["initial_y_m"], row["initial_x_m"])))


def plot_success_by_position(
    rows: Sequence[Mapping[str, Any]], fig: Figure | None = None
) -> Figure:
    """Success rate against the object's distance from the base and its heading (where it lies
    around the robot), per class, one row of two panels per grasp model, Wilson 95% intervals.

    Args:
        rows: ``trials.jsonl`` rows with the initial pose keys.
        fig: Draw into this figure (a new one if None).
    """
    rows = trials_only(rows)
    modes = _modes(rows)
    fig = fig or Figure(figsize=(10.0, 3.2 * len(modes)), layout="constrained")
    axes = np.atleast_2d(fig.subplots(len(modes), 2, sharey=True))
    (r0, r1), h = REGION_RADIUS, REGION_HEADING_DEG
    for row_axes, mode in zip(axes, modes, strict=True):
        for ax, fn, edges, label in (
            (row_axes[0], distance_m, np.linspace(r0, r1, 9), "distance from the base [m]"),
            (row_axes[1], position_heading_deg, np.linspace(-h, h, 13),
             "heading of the object from the base [deg] (0: straight ahead)"),
        ):  # fmt: skip
            for kind in _kinds(rows):
                sel = [r for r in rows if r["mode"] == mode and r["object"] == kind
                       and r.get("initial_x_m") is not None]  # fmt: skip
                if not sel:
                    continue
                vals = np.array([fn(r) for r in sel])
                ok = np.array([bool(r["success"]) for r in sel])
                c, rate, lo, hi, _ = _binned(vals, ok, edges)
                ax.errorbar(c, rate, yerr=[lo, hi], marker=KIND_MARKERS[kind], ms=4, capsize=2,
                            color=KIND_COLORS[kind], label=f"{kind} ({len(sel)})")  # fmt: skip
            ax.set_xlabel(label, fontsize=8)
            ax.set_ylim(-0.03, 1.05)
            ax.grid(alpha=0.3)
        row_axes[0].set_ylabel(f"{mode}: success rate")
        row_axes[1].legend(fontsize=7, loc="lower right")
    return fig


def _plot_success_by_key(
    rows: Sequence[Mapping[str, Any]],
    key: str,
    edges_m: np.ndarray,
    xlabel: str,
    fig: Figure | None,
) -> Figure:
    """Success rate against a row's length ``key`` [m] (shown in mm), per class, one panel per
    grasp model, Wilson 95% intervals per bin of ``edges_m`` (the last bin holds all beyond)."""
    rows = trials_only(rows)
    modes = _modes(rows)
    fig = fig or Figure(figsize=(5.2 * len(modes), 3.4), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(modes), sharey=True))
    for ax, mode in zip(axes, modes, strict=True):
        for kind in _kinds(rows):
            sel = [r for r in rows if r["mode"] == mode and r["object"] == kind
                   and r.get(key) is not None]  # fmt: skip
            if not sel:
                continue
            vals = np.array([r[key] for r in sel])
            ok = np.array([bool(r["success"]) for r in sel])
            c, rate, lo, hi, _ = _binned(vals, ok, edges_m)
            mm = 1e3 * np.array(c)
            ax.errorbar(mm, rate, yerr=[lo, hi], marker=KIND_MARKERS[kind], ms=4, capsize=2,
                        color=KIND_COLORS[kind], label=f"{kind} ({len(sel)})")  # fmt: skip
        ax.set_xlabel(xlabel)
        ax.set_title(mode, fontsize=9)
        ax.set_ylim(-0.03, 1.05)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("success rate")
    if axes[-1].get_legend_handles_labels()[0]:
        axes[-1].legend(fontsize=7, loc="lower left")
    return fig


def plot_success_by_height(rows: Sequence[Mapping[str, Any]], fig: Figure | None = None) -> Figure:
    """Success rate against the object's height as it lies (``initial_height_m``), per class,
    one panel per grasp model, Wilson 95% intervals per 10 mm bin."""
    edges = np.arange(0.020, 0.1201, 0.010)
    return _plot_success_by_key(rows, "initial_height_m", edges, "height as it lies [mm]", fig)


#: Bins of the gap to the nearest neighbour [m] (the last holds every gap beyond 50 mm).
GAP_EDGES_M = np.array([0.0, 0.005, 0.010, 0.015, 0.020, 0.030, 0.050, 0.080])


def plot_success_by_gap(rows: Sequence[Mapping[str, Any]], fig: Figure | None = None) -> Figure:
    """Success rate against the gap between the object's outline and its nearest neighbour's as
    the scene starts (``initial_gap_m``; rows of objects alone have none), per class, one panel
    per grasp model, Wilson 95% intervals per bin of :data:`GAP_EDGES_M`, the last bin every
    gap beyond 50 mm."""
    label = "gap to the nearest neighbour as it lies [mm] (last bin: beyond 50)"
    return _plot_success_by_key(rows, "initial_gap_m", GAP_EDGES_M, label, fig)


def plot_reach_map(rows: Sequence[Mapping[str, Any]], fig: Figure | None = None) -> Figure:
    """Where the robot can plan a pivot at all: the fraction of trials with no planning failure
    (:func:`reorient.evaluation.compare.is_plannable`) per cell of distance and heading around
    the base, all classes together, one polar panel per grasp model (the sampled region)."""
    rows = trials_only(rows)
    modes = _modes(rows)
    fig = fig or Figure(figsize=(4.8 * len(modes), 4.4), layout="constrained")
    (r0, r1), h = REGION_RADIUS, np.deg2rad(REGION_HEADING_DEG)
    r_edges, a_edges = np.linspace(r0, r1, 9), np.linspace(-h, h, 13)
    mesh = None
    for j, mode in enumerate(modes):
        ax = fig.add_subplot(1, len(modes), j + 1, projection="polar")
        sel = [r for r in rows if r["mode"] == mode and r.get("initial_x_m") is not None]
        d = np.array([distance_m(r) for r in sel])
        a = np.radians([position_heading_deg(r) for r in sel])
        ok = np.array([is_plannable(r) for r in sel], dtype=float)
        n, _, _ = np.histogram2d(a, d, [a_edges, r_edges])
        k, _, _ = np.histogram2d(a, d, [a_edges, r_edges], weights=ok)
        frac = np.where(n > 0, k / np.maximum(n, 1), np.nan)
        mesh = ax.pcolormesh(a_edges, r_edges, frac.T, cmap="RdYlGn", vmin=0.0, vmax=1.0)
        ax.set_theta_zero_location("N")  # type: ignore[attr-defined]  # +x (ahead) at the top
        ax.set_thetamin(-REGION_HEADING_DEG)  # type: ignore[attr-defined]
        ax.set_thetamax(REGION_HEADING_DEG)  # type: ignore[attr-defined]
        ax.set_rorigin(0.0)  # type: ignore[attr-defined]
        ax.set_ylim(0.0, r1)
        ax.set_title(f"{mode}: plannable {int(ok.sum())} of {len(sel)}", fontsize=9)
    if mesh is not None:
        fig.colorbar(mesh, ax=fig.axes, shrink=0.7, label="fraction of trials planned")
    fig.suptitle("Reach map: trials with a plan, by where the object lay (base at the centre, "
                 "0 deg = +x, straight ahead)", fontsize=9)  # fmt: skip
    return fig


def _palette(n: int) -> list[Any]:
    cmap = matplotlib.colormaps["tab10"]
    return [cmap((i + 3) % 10) for i in range(n)]


def _region_patch() -> Any:
    """The sampled region (annulus sector), drawn in the (y, x) axes of the failure map."""
    (r0, r1), h = REGION_RADIUS, np.deg2rad(REGION_HEADING_DEG)
    a = np.linspace(-h, h, 91)
    xy = np.concatenate([r1 * np.column_stack([np.cos(a), np.sin(a)]),
                         r0 * np.column_stack([np.cos(a[::-1]), np.sin(a[::-1])])])  # fmt: skip
    return Polygon(xy[:, ::-1], closed=True, fill=False, ls="--", ec="0.5", lw=0.8)


def write_plots(
    rows: Sequence[Mapping[str, Any]], summary: dict[str, Any], folder: str | Path
) -> list[Path]:
    """Write ``success.png``, ``errors.png``, ``failure_map.png``, ``radial_angle.png``,
    ``reach_map.png``, ``success_by_position.png``, ``success_by_height.png`` and
    ``success_by_gap.png`` into ``folder``.

    Returns:
        The paths written.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, fig in (
        ("success", plot_success(summary)),
        ("errors", plot_errors(rows)),
        ("failure_map", plot_failure_map(rows)),
        ("radial_angle", plot_success_by_radial_angle(rows)),
        ("reach_map", plot_reach_map(rows)),
        ("success_by_position", plot_success_by_position(rows)),
        ("success_by_height", plot_success_by_height(rows)),
        ("success_by_gap", plot_success_by_gap(rows)),
    ):
        path = folder / f"{name}.png"
        fig.savefig(path, dpi=120)
        paths.append(path)
    return paths
