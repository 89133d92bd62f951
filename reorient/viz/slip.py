"""Matplotlib drawings of rotational slippage and of rigid against slip (notebook 04).

The model change (:func:`draw_gripper_joints`, :func:`joint_table`), the hand and object turning
through a pivot (:func:`plot_rotations`, :func:`draw_pivot_section`), profiles along planned
pivots (:func:`plot_path_profiles`) and the comparison over scenes (:func:`plot_mode_bars`,
:func:`plot_mode_distributions`, :func:`plot_paired_scatter`, :func:`draw_outcome_top_view`).
Small read-outs the plots need live beside them: rotation angles about the pivot axis
(:func:`rotation_about_axis_deg`) and the outcome of a pair of rows (:func:`outcome`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import mujoco
import numpy as np
import numpy.typing as npt
from matplotlib.patches import Polygon
from scipy.spatial import ConvexHull
from scipy.spatial.transform import Rotation

from reorient.evaluation.compare import pose_key
from reorient.evaluation.stats import wilson_interval
from reorient.geometry.objects import ALL_KINDS, ObjectSpec, object_box
from reorient.planning.pivot import PivotPlan
from reorient.sim.clearance import HAND_BODIES, body_collision_geoms
from reorient.viz.edges import COLORS
from reorient.viz.evaluation import MODE_COLORS
from reorient.viz.pivot import FINGER_LENGTH

#: Colours and markers of the object classes in comparison figures (distinct from the modes').
KIND_STYLES = {
    "cuboid": ("tab:brown", "s"),
    "cylinder": ("tab:purple", "o"),
    "bottle": ("tab:olive", "^"),
}
#: Colours of the slip variant's joints in :func:`draw_gripper_joints`.
JOINT_COLORS = {
    "left_finger_pad_hinge": "tab:purple",
    "right_finger_pad_hinge": "tab:pink",
    "virtual_grasp_hinge": "tab:cyan",
}
#: The two views of :func:`draw_gripper_joints`: hand-frame axes drawn across and up the page.
GRIPPER_VIEWS = (("front: looking along $x_H$", 1, 2), ("side: looking along $y_H$", 0, 2))


def rotation_about_axis_deg(R: npt.ArrayLike, u: npt.ArrayLike) -> np.ndarray:
    """Signed rotation of each ``R[k]`` relative to ``R[0]`` about the unit axis ``u`` [deg].

    The rotation vector of the world-frame change :math:`R_k R_0^T`, projected on ``u``: for a
    rotation about ``u`` (the object's pivot) it is the angle itself, and a rotation about any
    axis perpendicular to ``u`` gives 0.

    Args:
        R: Rotations, shape (k, 3, 3).
        u: Unit axis, shape (3,).

    Returns:
        Angles, shape (k,) [deg].
    """
    R = np.asarray(R, dtype=float)
    rv = Rotation.from_matrix(R @ R[0].T).as_rotvec()
    return np.degrees(rv @ np.asarray(u, dtype=float))


def rotation_angle_deg(R: npt.ArrayLike) -> np.ndarray:
    """Angle of each ``R[k]`` relative to ``R[0]``, about whatever axis, shape (k,) [deg]."""
    R = np.asarray(R, dtype=float)
    return np.degrees(Rotation.from_matrix(R @ R[0].T).magnitude())


def plot_rotations(ax: Any, plan: PivotPlan, trace: Any) -> dict[str, np.ndarray]:
    """Object and hand rotation about the pivot axis during an executed pivot, against time.

    Planned curves are dashed, actual ones solid; the dotted curve is the object's rotation
    relative to the hand (the turn in the grasp that the slip joints absorb).

    Args:
        ax: A 2-D axes.
        plan: The executed plan.
        trace: Its :class:`reorient.rollout.controller.Trace` (``ObjectResult.pivot_trace``).

    Returns:
        The curves drawn [deg]: ``t`` [s] from the pivot's start, ``object_planned``,
        ``object_actual``, ``hand_planned``, ``hand_actual`` and ``in_hand``, each shape (k,).
    """
    t, X_WG, X_WO = trace.arrays()
    X_WG_p, X_WO_p = plan.planned_poses_at(t)
    u = plan.screw.u
    out = {
        "t": t - t[0],
        "object_planned": rotation_about_axis_deg(X_WO_p[:, :3, :3], u),
        "object_actual": rotation_about_axis_deg(X_WO[:, :3, :3], u),
        "hand_planned": rotation_about_axis_deg(X_WG_p[:, :3, :3], u),
        "hand_actual": rotation_about_axis_deg(X_WG[:, :3, :3], u),
    }
    out["in_hand"] = out["object_actual"] - out["hand_actual"]
    ax.plot(out["t"], out["object_planned"], "--", color="tab:orange", label="object, planned")
    ax.plot(out["t"], out["object_actual"], "-", color="tab:orange", alpha=0.7, label="object")
    ax.plot(out["t"], out["hand_planned"], "--", color="0.2", label="hand, planned")
    ax.plot(out["t"], out["hand_actual"], "-", color="0.2", alpha=0.7, label="hand")
    ax.plot(out["t"], out["in_hand"], ":", color="tab:purple", lw=2, label="object in the hand")
    ax.set(xlabel="t [s] from the pivot's start", ylabel="rotation about u [deg]")
    ax.legend(fontsize=7)
    return out


def _geom_points(model: mujoco.MjModel, data: mujoco.MjData, g: int) -> np.ndarray:
    """World points outlining geom ``g``: a mesh's vertices or a box's corners, shape (k, 3)."""
    R, p = data.geom_xmat[g].reshape(3, 3), data.geom_xpos[g]
    if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:
        k = model.geom_dataid[g]
        a = model.mesh_vertadr[k]
        local = model.mesh_vert[a : a + model.mesh_vertnum[k]]
    elif model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX:
        signs = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T
        local = signs * model.geom_size[g]
    else:
        raise ValueError(
            f"geom {g}: only meshes and boxes are drawn, got type {model.geom_type[g]}"
        )
    return local @ R.T + p


def draw_gripper_joints(
    axes: Sequence[Any],
    model: mujoco.MjModel,
    joints: Sequence[str] = (
        "left_finger_pad_hinge",
        "right_finger_pad_hinge",
        "virtual_grasp_hinge",
    ),
    finger_opening: float = 0.025,
    axis_length: float = 0.025,
) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Draw the gripper's collision geoms in the hand frame H, with joint axes and anchors.

    Two views (:data:`GRIPPER_VIEWS`), fingers pointing down the page (``z_H`` grows downward):
    the front view shows the closing axis ``y_H`` across the page, so the hinge axes appear as
    arrows through their anchors; the side view looks along ``y_H``, so they appear as circled
    dots. Hand and fingers are grey, the pad boxes black, the tcp a red cross.

    Args:
        axes: Two 2-D axes (front, side).
        model: A Panda model (the slip variant for the slip joints), at ``qpos0`` but for the
            fingers.
        joints: Joints to draw (hinges or slides).
        finger_opening: Position of each finger joint [m].
        axis_length: Half length of a drawn axis [m].

    Returns:
        Joint name -> (anchor, unit axis) in the hand frame, each shape (3,) [m].
    """

    data = mujoco.MjData(model)
    for name in ("finger_joint1", "finger_joint2"):
        data.qpos[model.joint(name).qposadr[0]] = finger_opening
    mujoco.mj_kinematics(model, data)
    hand = model.body("hand").id
    R_WH, p_WH = data.xmat[hand].reshape(3, 3), data.xpos[hand]
    for gs in body_collision_geoms(model, HAND_BODIES).values():
        for g in gs:
            pts = 1e3 * ((_geom_points(model, data, g) - p_WH) @ R_WH)  # hand frame [mm]
            pad = model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX
            for ax, (_, i, j) in zip(axes, GRIPPER_VIEWS, strict=True):
                xy = pts[:, [i, j]]
                hull = xy[ConvexHull(xy).vertices]
                face = "0.1" if pad else "0.75"
                ax.add_patch(Polygon(hull, closed=True, fc=face, ec="0.3", lw=0.5, alpha=0.7))
    out = {}
    for name in joints:
        j = model.joint(name).id
        anchor = R_WH.T @ (data.xanchor[j] - p_WH)
        axis = R_WH.T @ data.xaxis[j]
        out[name] = (anchor, axis)
        color = JOINT_COLORS.get(name, "tab:red")
        for ax, (_, i, k) in zip(axes, GRIPPER_VIEWS, strict=True):
            a2, d2 = 1e3 * anchor[[i, k]], axis[[i, k]]
            if np.linalg.norm(d2) > 0.5:  # the axis lies in the page: an arrow through the anchor
                tail, head = a2 - 1e3 * axis_length * d2, a2 + 1e3 * axis_length * d2
                ax.annotate(
                    "", head, tail, arrowprops={"arrowstyle": "->", "color": color, "lw": 2}
                )
            ax.plot(*a2, "o", ms=9, mfc="none", mec=color, mew=2, label=name)
            ax.plot(*a2, ".", ms=4, color=color)
    site = model.site("tcp").id
    p_tcp = 1e3 * (R_WH.T @ (data.site_xpos[site] - p_WH))
    for ax, (title, i, k) in zip(axes, GRIPPER_VIEWS, strict=True):
        ax.plot(*p_tcp[[i, k]], "x", color="tab:red", ms=8, mew=2, label="tcp")
        names = "xyz"
        ax.set(title=title, xlabel=f"${names[i]}_H$ [mm]", ylabel=f"${names[k]}_H$ [mm]")
        ax.set_aspect("equal")
        ax.autoscale_view()
        if not ax.yaxis_inverted():
            ax.invert_yaxis()
    return out


def joint_table(model: mujoco.MjModel, names: Sequence[str], frame_body: str = "hand") -> str:
    """Text table of joints read from a compiled model, at ``qpos0``.

    Columns: type, body, axis and anchor in the frame of ``frame_body`` [mm], damping
    [N m s/rad for hinges, N s/m for slides], armature [kg m^2 or kg], friction loss, range
    [deg for hinges, mm for slides; "-" unlimited] and the actuator that drives it ("passive" if
    none; through a tendon, its name in brackets).
    """
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    b = model.body(frame_body).id
    R_WF, p_WF = data.xmat[b].reshape(3, 3), data.xpos[b]
    types = {int(mujoco.mjtJoint.mjJNT_HINGE): "hinge", int(mujoco.mjtJoint.mjJNT_SLIDE): "slide"}
    rows = [
        f"{'joint':24} {'type':5} {'body':17} {'axis in ' + frame_body:>16} "
        f"{'anchor [mm]':>18} {'damping':>8} {'armature':>8} {'friction':>8} {'range':>14}"
        "  actuator"
    ]
    for name in names:
        jt = model.joint(name)
        j = jt.id
        kind = types.get(int(model.jnt_type[j]), str(model.jnt_type[j]))
        axis = R_WF.T @ data.xaxis[j]
        anchor = 1e3 * (R_WF.T @ (data.xanchor[j] - p_WF))
        if model.jnt_limited[j]:
            lo, hi = model.jnt_range[j]
            scale = np.degrees(1.0) if kind == "hinge" else 1e3
            rng = f"[{scale * lo:.1f}, {scale * hi:.1f}]"
        else:
            rng = "-"
        dof = model.jnt_dofadr[j]
        rows.append(
            f"{name:24} {kind:5} {model.body(model.jnt_bodyid[j]).name:17} "
            f"{_vec(axis, 2):>16} {_vec(anchor, 1):>18} {model.dof_damping[dof]:>8.0e} "
            f"{model.dof_armature[dof]:>8.0e} {model.dof_frictionloss[dof]:>8.0e} {rng:>14}  "
            f"{_actuator_of(model, j)}"
        )
    return "\n".join(rows)


def _vec(v: np.ndarray, digits: int) -> str:
    return "(" + ", ".join(f"{round(float(x), digits) + 0.0:.{digits}f}" for x in v) + ")"


def _actuator_of(model: mujoco.MjModel, j: int) -> str:
    """The actuator driving joint ``j``, directly or through a tendon, or ``"passive"``."""
    for a in range(model.nu):
        tid = model.actuator_trnid[a, 0]
        if model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT and tid == j:
            return model.actuator(a).name
        if model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_TENDON:
            adr, num = model.tendon_adr[tid], model.tendon_num[tid]
            for w in range(adr, adr + num):
                if model.wrap_type[w] == mujoco.mjtWrap.mjWRAP_JOINT and model.wrap_objid[w] == j:
                    return f"{model.actuator(a).name} ({model.tendon(tid).name})"
    return "passive"


def _section_basis(plan: PivotPlan) -> np.ndarray:
    """Unit horizontal direction across the pivot edge, toward the object's centre, shape (3,)."""
    z = np.array([0.0, 0.0, 1.0])
    e = np.cross(z, plan.screw.u)
    e /= np.linalg.norm(e)
    return e if (plan.X_WO_start[:3, 3] - plan.screw.point) @ e >= 0 else -e


def draw_pivot_section(
    ax: Any,
    obj: ObjectSpec,
    plan: PivotPlan,
    n_snapshots: int = 4,
    table_z: float = 0.0,
    color: Any = None,
) -> None:
    """Draw a pivot in the vertical plane across its edge: object outlines, tcp path, gripper.

    The horizontal coordinate is the distance from the edge across it [mm] (toward the object's
    start position), the vertical one the height above the table [mm]; the edge is at (0, 0).
    At ``n_snapshots`` waypoints (dark to light along the path) the object's box is outlined and
    the gripper drawn as its fingers (from the tcp back along ``-z_G``), the palm (along ``x_G``)
    and a stub toward the wrist, so a hand that keeps its orientation (slip) and one that turns
    with the object (rigid) look different at a glance.
    """

    color = color or MODE_COLORS.get(plan.mode, "k")
    e = _section_basis(plan)
    r = plan.screw.point

    def to2d(p_W: np.ndarray) -> np.ndarray:
        p = np.atleast_2d(p_W) - r
        return 1e3 * np.column_stack([p @ e, p[:, 2] + r[2] - table_z])

    n = len(plan.X_WO_path)
    for j, k in enumerate(np.round(np.linspace(0, n - 1, n_snapshots)).astype(int)):
        shade = 1.0 - 0.75 * j / max(1, n_snapshots - 1)  # dark at the start, light at the end
        xy = to2d(object_box(obj, plan.X_WO_path[k]).vertices)
        hull = xy[ConvexHull(xy).vertices]
        ax.fill(*hull.T, color="tab:orange", alpha=0.08 + 0.12 * (j == 0), lw=0)
        ax.plot(*np.vstack([hull, hull[:1]]).T, color="tab:orange", lw=0.8, alpha=shade)
        X = plan.X_WG_path[k]
        p, x_G, z_G = X[:3, 3], X[:3, 0], X[:3, 2]
        back = p - FINGER_LENGTH * z_G
        ax.plot(*to2d(np.stack([p, back])).T, color=color, lw=3, alpha=shade)
        ax.plot(
            *to2d(np.stack([back - 0.03 * x_G, back + 0.03 * x_G])).T,
            color=color,
            lw=3,
            alpha=shade,
        )
        ax.plot(*to2d(np.stack([back, back - 0.05 * z_G])).T, color=color, lw=5, alpha=shade)
    ax.plot(*to2d(plan.X_WG_path[:, :3, 3]).T, "--", color=color, lw=1, label="tcp path")
    ax.axhline(0.0, color="0.4", lw=1.0)
    ax.plot(0.0, 1e3 * (r[2] - table_z), "o", color=COLORS["axis"], label="pivot edge")
    ax.set(xlabel="across the edge [mm]", ylabel="height above table [mm]")
    ax.set_aspect("equal")


def plot_path_profiles(axes: Sequence[Any], plans: dict[str, PivotPlan], table_z: float = 0.0):
    """Three profiles along planned pivots against time: the hand's lowest point, manipulability,
    and rotation (hand orientation and joint 7).

    Args:
        axes: Three 2-D axes.
        plans: Label -> plan; colours follow the plan's mode (:data:`MODE_COLORS`).
        table_z: Height of the table top [m].

    Returns:
        Label -> ``{"t", "hand_low", "tcp", "manipulability", "hand_rotation", "joint7"}``,
        arrays over the waypoints [s, m, m, -, deg, deg].
    """

    out = {}
    for label, plan in plans.items():
        color = MODE_COLORS.get(plan.mode)
        n = len(plan.X_WG_path)
        t = np.linspace(0.0, plan.duration, n)  # waypoints are evenly spaced in time
        _, low = plan.hand_lowest_z()
        q = plan.pivot_ik.q
        c = {
            "t": t,
            "hand_low": low - table_z,
            "tcp": plan.X_WG_path[:, 2, 3] - table_z,
            "manipulability": plan.pivot_ik.manipulability,
            "hand_rotation": rotation_angle_deg(plan.X_WG_path[:, :3, :3]),
            "joint7": np.degrees(q[:, 6] - q[0, 6]),
        }
        out[label] = c
        axes[0].plot(t, 1e3 * c["hand_low"], color=color, label=f"{label}: hand and fingers")
        axes[0].plot(t, 1e3 * c["tcp"], ":", color=color, label=f"{label}: tcp")
        axes[1].plot(t, c["manipulability"], color=color, label=label)
        axes[2].plot(t, c["hand_rotation"], color=color, label=f"{label}: hand orientation")
        axes[2].plot(t, c["joint7"], "--", color=color, label=f"{label}: joint 7")
    axes[0].set(xlabel="t [s]", ylabel="height above table [mm]", title="lowest point of the hand")
    axes[0].set_ylim(bottom=0.0)
    axes[1].set(xlabel="t [s]", ylabel="w(q)", title="manipulability along the path")
    axes[1].set_ylim(bottom=0.0)
    axes[2].set(xlabel="t [s]", ylabel="[deg] from the start", title="wrist rotation")
    for ax in axes:
        ax.legend(fontsize=7)
    return out


def plot_mode_bars(ax: Any, cmp: Any, quantity: str = "success") -> None:
    """Bars per object class and mode of a :class:`reorient.evaluation.compare.Comparison`.

    Args:
        ax: A 2-D axes.
        cmp: The comparison.
        quantity: ``"success"`` (success rate) or ``"plannable"`` (fraction of poses planned);
            error bars are Wilson 95% intervals, the labels ``k/n``.
    """

    if quantity not in ("success", "plannable"):
        raise ValueError(f"quantity must be 'success' or 'plannable', got {quantity!r}")
    kinds = list(dict.fromkeys(s.object for s in cmp.stats))
    x = np.arange(len(kinds))
    w = 0.8 / len(cmp.modes)
    for j, mode in enumerate(cmp.modes):
        stats = [cmp.get(k, mode) for k in kinds]
        k_n = [(s.successes if quantity == "success" else s.plannable, s.trials) for s in stats]
        p = np.array([k / n for k, n in k_n])
        ci = np.array([wilson_interval(k, n) for k, n in k_n])
        pos = x + (j - 0.5 * (len(cmp.modes) - 1)) * w
        ax.bar(
            pos,
            100 * p,
            w,
            color=MODE_COLORS.get(mode),
            label=mode,
            yerr=100 * np.abs(ci.T - p),
            capsize=3,
        )
        for xi, (k, n) in zip(pos, k_n, strict=True):
            ax.text(xi, 2, f"{k}/{n}", ha="center", va="bottom", fontsize=7, color="white")
    ax.set_xticks(x, kinds)
    title = "success rate" if quantity == "success" else "poses with a plan"
    ax.set(ylabel="[%]", ylim=(0, 105), title=f"{title} (Wilson 95% interval)")
    ax.legend(fontsize=8, loc="lower right")


def _pair_modes(pairs: Sequence[tuple[dict, dict]]) -> tuple[str, str]:
    if not pairs:
        raise ValueError("no pairs to draw")
    return pairs[0][0]["mode"], pairs[0][1]["mode"]


def plot_mode_distributions(
    ax: Any, pairs: Sequence[tuple[dict, dict]], key: str, scale: float = 1.0, ylabel: str = ""
) -> None:
    """Box plots with the points of a row key per object class and mode (executed pivots only).

    Args:
        ax: A 2-D axes.
        pairs: Rows joined pose for pose (:func:`reorient.evaluation.compare.paired_rows`).
        key: A row key, e.g. ``"hand_clearance_m"``; rows without it are left out.
        scale: Multiplies the values (e.g. 1e3 for mm).
        ylabel: Label of the value axis.
    """
    modes = _pair_modes(pairs)
    kinds = list(dict.fromkeys(a["object"] for a, _ in pairs))
    rng = np.random.default_rng(0)  # fixed jitter, so the figure is the same every run
    w = 0.35
    for i, kind in enumerate(kinds):
        for j, mode in enumerate(modes):
            v = [
                scale * p[j][key]
                for p in pairs
                if p[j]["object"] == kind and p[j].get(key) is not None
            ]
            if not v:
                continue
            pos = i + (j - 0.5) * w
            ax.boxplot(
                [v],
                positions=[pos],
                widths=0.8 * w,
                showfliers=False,
                medianprops={"color": "k"},
                boxprops={"color": MODE_COLORS.get(mode)},
            )
            ax.scatter(
                pos + rng.uniform(-0.1, 0.1, len(v)) * w,
                v,
                s=8,
                color=MODE_COLORS.get(mode),
                alpha=0.6,
                zorder=3,
            )
    ax.set_xticks(range(len(kinds)), kinds)
    for mode in modes:
        ax.scatter([], [], color=MODE_COLORS.get(mode), label=mode)
    ax.set(ylabel=ylabel)
    ax.legend(fontsize=8)


def plot_paired_scatter(
    ax: Any, pairs: Sequence[tuple[dict, dict]], key: str, scale: float = 1.0, label: str = ""
) -> int:
    """One point per pose executed in both modes: the key's value in the first mode against the
    second, a marker per object class, and the diagonal. Returns the number of points."""

    modes = _pair_modes(pairs)
    both = [(a, b) for a, b in pairs if a.get(key) is not None and b.get(key) is not None]
    vals = []
    for kind in [k for k in ALL_KINDS if any(a["object"] == k for a, _ in both)]:
        xy = np.array([(scale * a[key], scale * b[key]) for a, b in both if a["object"] == kind])
        color, marker = KIND_STYLES.get(kind, ("k", "o"))
        ax.scatter(*xy.T, marker=marker, color=color, s=18, alpha=0.7, label=kind)
        vals.append(xy)
    if vals:
        v = np.concatenate(vals)
        lo, hi = v.min(), v.max()
        ax.plot([lo, hi], [lo, hi], color="0.5", lw=0.8, ls="--")
    ax.set(xlabel=f"{modes[0]}: {label}", ylabel=f"{modes[1]}: {label}")
    ax.legend(fontsize=8)
    return len(both)


def outcome(pair: tuple[dict, dict]) -> str:
    """``"both"``, ``"only <mode>"`` or ``"neither"``: which modes solved a paired pose."""
    (a, b) = pair
    if a["success"] and b["success"]:
        return "both"
    if a["success"] or b["success"]:
        return f"only {(a if a['success'] else b)['mode']}"
    return "neither"


def draw_outcome_top_view(
    ax: Any,
    pairs: Sequence[tuple[dict, dict]],
    objects: dict,
    kind: str | None = None,
    label_only: bool = True,
) -> dict[str, int]:
    """Top view of the table: each pose's footprint at its initial pose, coloured by outcome.

    Poses solved by both modes are grey outlines, those only one mode solves filled (green for the
    second mode of the pairs, red for the first), those neither solves black. A short line from
    each centre shows the horizontal direction of the axis that should end vertical (its first
    upright axis), which decides whether the rigid grasp can reach the end of the pivot.

    Args:
        ax: A 2-D axes.
        pairs: Rows joined pose for pose (:func:`reorient.evaluation.compare.paired_rows`).
        objects: Pose key -> :class:`reorient.sim.sampling.PlacedObject`
            (:func:`reorient.evaluation.compare.scene_objects`).
        kind: Draw only this object class (None: all).
        label_only: Write ``scene/object_index`` next to the poses only one mode solves.

    Returns:
        Outcome -> number of poses drawn.
    """

    modes = _pair_modes(pairs)
    colors = {
        "both": "none",
        f"only {modes[1]}": "tab:green",
        f"only {modes[0]}": "tab:red",
        "neither": "0.15",
    }
    counts = dict.fromkeys(colors, 0)
    for pair in pairs:
        if kind is not None and pair[0]["object"] != kind:
            continue
        key = pose_key(pair[0])
        placed = objects[key]
        what = outcome(pair)
        counts[what] += 1
        xy = object_box(placed.spec, placed.X_WO).vertices[:, :2]
        ax.add_patch(
            Polygon(xy[ConvexHull(xy).vertices], closed=True, fc=colors[what], ec="0.35", lw=0.6,
                    alpha=0.6)
        )  # fmt: skip
        c = placed.X_WO[:2, 3]
        up = placed.spec.upright_axes_W(placed.X_WO)[0][:2]
        ax.plot(*np.stack([c, c + 0.04 * up]).T, color="0.2", lw=0.8)
        if label_only and what.startswith("only"):
            ax.text(*c, f"{key[1]}/{key[2]}", fontsize=6, ha="center", va="center")
    ax.scatter(0.0, 0.0, marker="s", s=60, color=COLORS["base"], label="robot base")
    for what, c in colors.items():
        ax.add_patch(Polygon(np.zeros((3, 2)), fc=c, ec="0.35", label=f"{what} ({counts[what]})"))
    ax.autoscale_view()
    ax.set(xlabel="x [m]", ylabel="y [m]", title=f"initial poses: {kind or 'all objects'}")
    ax.set_aspect("equal")
    ax.legend(fontsize=7, loc="upper left")
    return counts
