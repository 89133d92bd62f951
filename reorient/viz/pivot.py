"""Matplotlib drawings of a planned and executed pivot (notebook 03): frames, the gripper, the
planned paths, the screw axis, and a text table of trial metrics.

What is drawn is computed elsewhere: the plan in :mod:`reorient.planning.pivot` (the planned poses
at the times of an executed trace: :meth:`~reorient.planning.pivot.PivotPlan.planned_poses_at`), the
rollout in :mod:`reorient.rollout.episode`, the robot's lowest points along a joint path in
:mod:`reorient.sim.clearance`. The figures of rotational slippage (notebook 04) are in
:mod:`reorient.viz.slip`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
import numpy.typing as npt

from reorient.geometry.edges import PivotScrew
from reorient.geometry.objects import ObjectSpec, object_box
from reorient.planning.pivot import PivotPlan
from reorient.viz.edges import COLORS, draw_box, draw_cuboid, set_equal_3d

#: Colours of the frame axes x, y, z.
AXIS_COLORS = ("tab:red", "tab:green", "tab:blue")
#: Finger length drawn by :func:`draw_gripper`, from the tcp back along -z_G [m].
FINGER_LENGTH = 0.054


def draw_frame(
    ax: Any, X_WA: npt.ArrayLike, scale: float = 0.04, label: str | None = None, lw: float = 1.5
) -> None:
    """Draw frame A as red/green/blue arrows along its x/y/z axes, ``scale`` [m] long."""
    X = np.asarray(X_WA, dtype=float)
    p = X[:3, 3]
    for k, color in enumerate(AXIS_COLORS):
        ax.quiver(*p, *(scale * X[:3, k]), color=color, lw=lw, arrow_length_ratio=0.2)
    if label:
        ax.text(*(p + 0.3 * scale * X[:3, 0]), f" {label}", fontsize=8)


def draw_gripper(ax: Any, X_WG: npt.ArrayLike, width: float, color: Any = "0.2") -> None:
    """Schematic parallel gripper at tcp pose ``X_WG`` (4, 4), pads ``width`` [m] apart.

    Two fingers along ``z_G`` at ``+-width / 2`` along the closing axis ``y_G``, ending at the
    tcp, joined by a palm bar ``FINGER_LENGTH`` behind it, and a stub toward the wrist.
    """
    X = np.asarray(X_WG, dtype=float)
    p, y, z = X[:3, 3], X[:3, 1], X[:3, 2]
    half = 0.5 * width + 0.008
    back = p - FINGER_LENGTH * z
    for side in (-1.0, 1.0):
        ax.plot(*np.stack([back + side * half * y, p + side * half * y]).T, color=color, lw=1.5)
    ax.plot(*np.stack([back - half * y, back + half * y]).T, color=color, lw=1.5)
    ax.plot(*np.stack([back, back - 0.04 * z]).T, color=color, lw=2.5)


def draw_pivot_plan(
    ax: Any,
    obj: ObjectSpec,
    plan: PivotPlan,
    n_snapshots: int = 5,
    table_z: float = 0.0,
    gripper: bool = True,
) -> None:
    """Draw a planned pivot: the object at ``n_snapshots`` path points, the tcp path and frames.

    Each snapshot is the object's box at ``X_WO(s)`` (solid at the start, wireframe after,
    coloured from dark to light along the path) with the grasp frame ``X_WG(s)`` and, if
    ``gripper``, a schematic gripper; the tcp path is a black line and the screw axis purple.
    The view looks along the screw axis, 25 degrees off it, so the arcs show as arcs.
    """
    n = len(plan.X_WO_path)
    idx = np.round(np.linspace(0, n - 1, n_snapshots)).astype(int)
    pts = [plan.X_WG_path[:, :3, 3]]
    for j, k in enumerate(idx):
        box = object_box(obj, plan.X_WO_path[k])
        color = plt.cm.viridis(j / max(1, n_snapshots - 1))
        if j == 0:
            draw_cuboid(ax, box)
        draw_box(ax, box, color=color, ls="-", lw=1.0)
        draw_frame(ax, plan.X_WG_path[k], scale=0.03)
        if gripper:
            draw_gripper(ax, plan.X_WG_path[k], plan.grasp.width, color=color)
        pts.append(box.vertices)
    ax.plot(*plan.X_WG_path[:, :3, 3].T, color="k", lw=1.2, label="tcp path $p_{WG}(s)$")
    draw_screw_axis(ax, plan.screw)
    set_equal_3d(ax, np.concatenate(pts))
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    gx, gy = np.meshgrid([x0, x1], [y0, y1])
    ax.plot_surface(gx, gy, np.full_like(gx, table_z), color="0.6", alpha=0.15, lw=0)
    view_along_axis(ax, plan.screw.u)


def view_along_axis(ax: Any, u: npt.ArrayLike, off_deg: float = 25.0, elev: float = 12.0) -> None:
    """Point a 3-D axes' camera along the horizontal direction ``u`` (3,), ``off_deg`` aside."""
    d = np.asarray(u, dtype=float)
    ax.view_init(elev=elev, azim=float(np.degrees(np.arctan2(d[1], d[0]))) + off_deg)


def draw_screw_axis(ax: Any, screw: PivotScrew, length: float = 0.08) -> None:
    """Draw the screw axis: a line through ``screw.point`` along ``u``, arrow ``length`` [m]."""
    p, u = screw.point, screw.u
    ax.plot(*np.stack([p - length * u, p + length * u]).T, color=COLORS["axis"], lw=1.0)
    ax.quiver(*p, *(length * u), color=COLORS["axis"], lw=2.0, label="screw axis $u$")


def plot_xyz(
    axes: Sequence[Any],
    t: npt.ArrayLike,
    planned: npt.ArrayLike,
    actual: npt.ArrayLike,
    name: str,
) -> None:
    """Per-axis planned (dashed) and actual (solid) positions (k, 3) [m] against time ``t``."""
    P, A = np.asarray(planned, dtype=float), np.asarray(actual, dtype=float)
    for k, (ax, axis) in enumerate(zip(axes, "xyz", strict=True)):
        ax.plot(t, P[:, k], "--", color=AXIS_COLORS[k], label="planned")
        ax.plot(t, A[:, k], "-", color=AXIS_COLORS[k], alpha=0.7, label="actual")
        ax.set(xlabel="t [s]", ylabel=f"{axis} [m]", title=f"{name} {axis}")
        ax.legend(fontsize=7)


def metrics_table(results: Sequence[Any]) -> str:
    """Text table of judged :class:`reorient.rollout.results.ObjectResult` records, one row each."""
    head = (
        f"{'object':26s} {'edge':>4} {'theta':>6} {'success':>7} {'failure':>10} {'tilt':>6} "
        f"{'pos err':>7} {'yaw err':>7} {'score':>6}\n"
        f"{'':26s} {'':>4} {'[deg]':>6} {'':>7} {'':>10} {'[deg]':>6} {'[mm]':>7} "
        f"{'[deg]':>7} {'':>6}"
    )
    rows = [head]
    for r in results:
        m = r.metrics
        rows.append(
            f"{r.label:26s} {r.edge:>4d} {r.theta_deg:>6.1f} {m.success!s:>7} "
            f"{m.failure or '-':>10} {m.tilt_deg:>6.2f} {1e3 * m.position_error_m:>7.1f} "
            f"{m.yaw_error_deg:>7.2f} {m.seed_score:>6.1f}"
        )
    return "\n".join(rows)
