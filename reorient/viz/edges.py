"""Matplotlib 3-D drawings and text tables of oriented boxes and their pivot edges.

Only presentation lives here; what is drawn is computed by :mod:`reorient.geometry.obb` and
:mod:`reorient.geometry.edges`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt
from matplotlib.ticker import MaxNLocator
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from reorient.geometry.edges import PivotScrew, edge_report, grasp_width, ground_edges, pivot_screw
from reorient.geometry.obb import OrientedBox
from reorient.geometry.objects import ObjectSpec, object_box, object_mesh

#: Colours used by :func:`draw_pivot_scene`.
COLORS = {
    "object": "tab:orange",
    "box": "0.35",
    "ground": "tab:blue",
    "candidate": "tab:green",
    "chosen": "tab:red",
    "axis": "tab:purple",
    "base": "black",
}


def set_equal_3d(ax: Any, points: npt.ArrayLike, pad: float = 0.02) -> None:
    """Give a 3-D axes equal scale on x, y, z around ``points`` (n, 3) [m]."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    lo, hi = pts.min(axis=0) - pad, pts.max(axis=0) + pad
    mid, half = (lo + hi) / 2.0, (hi - lo).max() / 2.0
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_zlim(mid[2] - half, mid[2] + half)
    ax.set_box_aspect((1.0, 1.0, 1.0))
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(MaxNLocator(4))
    ax.tick_params(labelsize=7)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")


def draw_box(ax: Any, box: OrientedBox, **kwargs: Any) -> None:
    """Draw the 12 edges of ``box`` as a wireframe (keyword arguments go to ``ax.plot``)."""
    style = {"color": COLORS["box"], "lw": 0.8, "ls": "--"} | kwargs
    for p, q in box.edges:
        ax.plot(*np.stack([p, q]).T, **style)


def draw_cuboid(ax: Any, box: OrientedBox, color: str = COLORS["object"], alpha: float = 0.25):
    """Draw the box as a solid cuboid (the object itself for a cuboid primitive)."""
    v = box.vertices
    faces = []
    for i in range(3):
        for bit in (0, 1):
            ks = [k for k in range(8) if ((k >> i) & 1) == bit]
            a, b, c, d = ks  # order the 4 corners of the face around its boundary
            faces.append(v[[a, b, d, c]])
    ax.add_collection3d(Poly3DCollection(faces, facecolor=color, alpha=alpha, edgecolor="none"))


def draw_cylinder(
    ax: Any, radius: float, height: float, X_WO: npt.ArrayLike, color: str = COLORS["object"]
) -> None:
    """Draw a cylinder of ``radius`` and ``height`` [m] along body z of pose ``X_WO`` (4, 4)."""
    X = np.asarray(X_WO, dtype=float)
    t, h = np.meshgrid(np.linspace(0.0, 2.0 * np.pi, 33), [-height / 2.0, height / 2.0])
    p_O = np.stack([radius * np.cos(t), radius * np.sin(t), h], axis=-1)
    p_W = p_O @ X[:3, :3].T + X[:3, 3]
    ax.plot_surface(p_W[..., 0], p_W[..., 1], p_W[..., 2], color=color, alpha=0.35, lw=0)
    for k in range(2):
        ax.plot(*p_W[k].T, color=color, lw=1.0)


def draw_mesh(
    ax: Any,
    vertices_W: npt.ArrayLike,
    faces: npt.ArrayLike,
    color: str = COLORS["object"],
    alpha: float = 0.35,
) -> None:
    """Draw a triangle mesh as a solid: its vertices (n, 3) in world [m] and faces (m, 3), every
    face (a scan's 16,000 take matplotlib about a second)."""
    v, f = np.asarray(vertices_W, dtype=float), np.asarray(faces)
    ax.add_collection3d(Poly3DCollection(v[f], facecolor=color, alpha=alpha, edgecolor="none"))


def draw_object(
    ax: Any, spec: ObjectSpec, X_WO: npt.ArrayLike, color: str = COLORS["object"]
) -> None:
    """Draw the object itself as a solid at pose ``X_WO`` (4, 4): a cuboid's box, a cylinder's
    surface, a scan's (the bottle's too) visual mesh."""
    X = np.asarray(X_WO, dtype=float)
    if spec.is_mesh:
        mesh = object_mesh(spec.kind)
        draw_mesh(ax, np.asarray(mesh.vertices) @ X[:3, :3].T + X[:3, 3], mesh.faces, color)
    elif spec.shape == "cylinder":
        radius, height = spec.size
        draw_cylinder(ax, radius, height, X, color=color)
    else:
        draw_cuboid(ax, object_box(spec, X), color=color)


def draw_points(
    ax: Any, points_W: npt.ArrayLike, n: int = 1500, color: str = COLORS["object"]
) -> None:
    """Scatter an evenly strided subset of at most ``n`` object points (k, 3) [m]."""
    pts = np.asarray(points_W, dtype=float)
    pts = pts[:: max(1, len(pts) // n)]
    ax.scatter(*pts.T, s=1.0, color=color, alpha=0.5, depthshade=False)


def draw_pivot_scene(
    ax: Any,
    box: OrientedBox,
    candidates: list[PivotScrew],
    chosen: PivotScrew | None,
    table_z: float,
    base_xy: npt.ArrayLike = (0.0, 0.0),
    tol: float = 0.005,
    arrow: float = 0.08,
) -> None:
    """Draw the OBB, its ground edges, the admissible candidates, the chosen edge and its axis.

    Draw the object itself first (:func:`draw_object`). Ground edges are blue, candidates green
    (labelled with their index), the chosen edge thick red with the screw axis ``u`` as a purple
    arrow of length ``arrow`` [m] from its midpoint; a black arrow on the table points from the
    chosen edge toward the robot base at ``base_xy`` [m] (use :func:`draw_top_view` to see the
    base itself). The table is a grey plane, and the view looks at the box's longest side from 30
    degrees off its normal.
    """
    draw_box(ax, box)
    for i in ground_edges(box, table_z, tol):
        ax.plot(*box.edges[i].T, color=COLORS["ground"], lw=2.0)
    for c in candidates:
        ax.plot(*box.edges[c.edge_index].T, color=COLORS["candidate"], lw=3.0)
        ax.text(*c.point, f" {c.edge_index}", color=COLORS["candidate"], fontsize=9)
    pts = [box.vertices]
    if chosen is not None:
        ax.plot(*box.edges[chosen.edge_index].T, color=COLORS["chosen"], lw=5.0)
        ax.quiver(*chosen.point, *(arrow * chosen.u), color=COLORS["axis"], lw=2.0)
        to_base = np.r_[np.asarray(base_xy, dtype=float) - chosen.point[:2], 0.0]
        to_base *= arrow / max(float(np.linalg.norm(to_base)), 1e-9)
        ax.quiver(*chosen.point, *to_base, color=COLORS["base"], lw=1.0)
        ax.text(*(chosen.point + to_base), "base", color=COLORS["base"], fontsize=8)
        pts += [chosen.point + arrow * chosen.u, chosen.point + to_base]
    set_equal_3d(ax, np.concatenate([np.reshape(p, (-1, 3)) for p in pts]))
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    gx, gy = np.meshgrid([x0, x1], [y0, y1])
    ax.plot_surface(gx, gy, np.full_like(gx, table_z), color="0.6", alpha=0.15, lw=0)
    long_axis = box.R_WB[:, int(np.argmax(box.extents))]
    azim = np.degrees(np.arctan2(long_axis[1], long_axis[0])) + 60.0  # long side seen from aside
    ax.view_init(elev=25.0, azim=azim)


def draw_top_view(
    ax: Any,
    boxes: list[OrientedBox],
    chosen: list[PivotScrew | None],
    base_xy: npt.ArrayLike = (0.0, 0.0),
    labels: list[str] | None = None,
) -> None:
    """Top view (x, y) of several boxes, their chosen edges (red) and the robot base (square)."""
    base = np.asarray(base_xy, dtype=float)
    ax.scatter(*base, color=COLORS["base"], marker="s", s=60, label="robot base")
    for k, (box, c) in enumerate(zip(boxes, chosen, strict=True)):
        for p, q in box.edges:
            ax.plot([p[0], q[0]], [p[1], q[1]], color=COLORS["box"], lw=0.6)
        if c is not None:
            ax.plot(*box.edges[c.edge_index][:, :2].T, color=COLORS["chosen"], lw=3.0)
            ax.plot(*np.stack([base, c.point[:2]]).T, color=COLORS["base"], ls=":", lw=0.8)
        if labels is not None:
            ax.text(*box.center[:2], f"  {labels[k]}", fontsize=8)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def candidate_table(
    box: OrientedBox,
    up_axes_W: npt.ArrayLike,
    table_z: float,
    base_xy: npt.ArrayLike = (0.0, 0.0),
    chosen: PivotScrew | None = None,
    tol: float = 0.005,
) -> str:
    """Text table of the ground edges: length, grasp width, theta, distance to base, status.

    theta is shown wherever a pivot stands the object up, even if the grasp is too wide; the
    status column is ``admissible`` (``chosen`` for ``chosen``) or the first check that failed.
    """
    rows = [
        f"{'edge':>4} {'axis':>4} {'length':>8} {'grasp w':>8} {'theta':>7} {'to base':>8}  status",
        f"{'':>4} {'':>4} {'[mm]':>8} {'[mm]':>8} {'[deg]':>7} {'[m]':>8}",
    ]
    report = edge_report(box, up_axes_W, table_z, tol, base_xy=base_xy)
    base = np.asarray(base_xy, dtype=float)
    for i in ground_edges(box, table_z, tol):
        screw, why = report[i]
        length = 1000.0 * box.extents[box.edge_axis[i]]
        dist = float(np.linalg.norm(box.edges[i].mean(axis=0)[:2] - base))
        width = 1000.0 * grasp_width(box, int(i))
        try:
            theta = f"{np.rad2deg(pivot_screw(box, int(i), up_axes_W, table_z).theta):.1f}"
        except ValueError:
            theta = "-"
        if screw is not None and chosen is not None and chosen.edge_index == i:
            why = "chosen"
        axis = box.edge_axis[i]
        rows.append(f"{i:>4} {axis:>4} {length:>8.1f} {width:>8.1f} {theta:>7} {dist:>8.3f}  {why}")
    return "\n".join(rows)
