"""Rigid grasp against rotational slippage over the same scenes, and the hand's clearance.

The comparison reads the rows of an ``evaluate --mode both`` run (``trials.jsonl``) and joins them
pose for pose on ``(seed, scene, object_index)``: scene ``i`` is drawn from ``(seed, i)`` alone, so
the two rows of a pair start from the same fallen pose. Per object class and mode it reports

- the success rate with its Wilson 95% interval;
- the fraction of poses the mode can plan at all: not labelled with a planning failure
  (:data:`PLANNING_FAILURES`, see :data:`reorient.metrics.FAILURE_DESCRIPTIONS`);
- over the executed pivots: the median and minimum hand-to-table clearance (``hand_clearance_m``),
  the median clearance at the end of the pivot (``hand_clearance_end_m``), the median total wrist
  rotation (``wrist_rotation_deg``: the travel of joint 7, not the hand's change of orientation)
  and the median of the path's smallest manipulability index (``manipulability_min``);
- the poses only one mode solves.

Only paired poses count, so both modes are judged on exactly the same set. The path statistics
cover the pivots each mode executed, so a rigid median is over the poses rigid can reach.

The clearance is the height above the table of the lowest point of the hand's and fingers'
collision geoms along the planned pivot (:func:`hand_clearance`), which the scene runner stores
in every executed row. The tcp height (``min_tcp_height_m``) is no substitute: the tcp lies
between the fingertips, while the fingertips reach about 1 cm past it and the palm, with a rigid
grasp, swings back toward the table as the hand turns with the object. The minimum usually falls
where the fingers close, before anything turns, and so is nearly the same in both modes; the
clearance at the end of the pivot is where they differ.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cache
from typing import Any

import mujoco
import numpy as np
import numpy.typing as npt

from reorient.evaluation import wilson_interval
from reorient.metrics import PLANNING_FAILURES  # labels that mean "no plan" for this pose
from reorient.objects import OBJECT_KINDS
from reorient.pivot import PIVOT_MODES, PivotPlan
from reorient.sampling import PlacedObject, sample_scene, scene_rng
from reorient.scene import SLIP_JOINTS, TABLE_Z, panda_spec
from reorient.screw import time_scaling

#: The robot bodies nearest the object, whose lowest point notebook 03 checks against the table.
DISTAL_BODIES = ("link5", "link6", "link7", "hand", "left_finger", "right_finger")
#: Bodies that make up "the hand" for :func:`hand_clearance` (with their ``*_pad`` children).
HAND_BODIES = ("hand", "left_finger", "right_finger")
#: :func:`hand_clearance` checks every k-th planned pivot waypoint (and the last): 21 of 60.
CLEARANCE_EVERY = 3

PoseKey = tuple[int, int, int]  # (seed, scene, object_index)


# --- Lowest point of the robot's collision geoms -------------------------------------------------


def geom_lowest_z(model: mujoco.MjModel, data: mujoco.MjData, g: int) -> float:
    """Height of the lowest point of geom ``g`` at the current kinematics (``data``) [m].

    Meshes use their vertices (the convex hull MuJoCo collides with has the same lowest point),
    boxes their half sizes, spheres, capsules and cylinders their radius and half length.
    """
    R, p = data.geom_xmat[g].reshape(3, 3), data.geom_xpos[g]
    size = model.geom_size[g]
    kind = model.geom_type[g]
    if kind == mujoco.mjtGeom.mjGEOM_MESH:
        k = model.geom_dataid[g]
        a = model.mesh_vertadr[k]
        v = model.mesh_vert[a : a + model.mesh_vertnum[k]]
        return float((v @ R[2] + p[2]).min())
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        return float(p[2] - np.abs(R[2]) @ size)
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        return float(p[2] - size[0])
    if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        return float(p[2] - abs(R[2, 2]) * size[1] - size[0])
    if kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return float(
            p[2] - abs(R[2, 2]) * size[1] - np.sqrt(max(0.0, 1.0 - R[2, 2] ** 2)) * size[0]
        )
    raise ValueError(f"geom {g}: unsupported type {kind} (mesh, box, sphere, capsule, cylinder)")


def body_collision_geoms(model: mujoco.MjModel, bodies: Sequence[str]) -> dict[str, list[int]]:
    """Collision geoms of each body, including those of its child bodies named ``{body}_*``.

    A collision geom is one that can collide (``contype`` or ``conaffinity`` non-zero): the stock
    Panda puts them in geom group 3, but the slip variant's pad boxes sit in group 0 on the child
    bodies ``left_finger_pad`` and ``right_finger_pad``, which are counted with their finger.
    """
    out: dict[str, list[int]] = {}
    for name in bodies:
        b = model.body(name).id
        owners = {b} | {
            c
            for c in range(model.nbody)
            if model.body_parentid[c] == b and model.body(c).name.startswith(f"{name}_")
        }
        out[name] = [
            g
            for g in range(model.ngeom)
            if model.geom_bodyid[g] in owners
            and (model.geom_contype[g] != 0 or model.geom_conaffinity[g] != 0)
        ]
    return out


def robot_lowest_points(
    model: mujoco.MjModel,
    q: npt.ArrayLike,
    bodies: Sequence[str] = DISTAL_BODIES,
    finger_opening: float = 0.04,
    joint_q: Mapping[str, npt.ArrayLike] | None = None,
) -> dict[str, np.ndarray]:
    """Height of the lowest point of each body's collision geoms along a joint path [m].

    Runs ``mj_kinematics`` on a scratch ``MjData`` per configuration; nothing is simulated.

    Args:
        model: A model holding the Panda (e.g. ``PandaIK().model``), joints ``joint1..7`` in it.
        q: Arm configurations, shape (n, 7) [rad].
        bodies: Names of the bodies to measure (see :func:`body_collision_geoms`).
        finger_opening: Position of each finger joint [m].
        joint_q: Positions of further joints by name, each shape (n,) (e.g. the slip variant's
            pad hinges) [rad or m]; joints not given stay at ``qpos0``.

    Returns:
        Body name -> lowest z of its collision geoms, shape (n,) [m].
    """
    Q = np.atleast_2d(np.asarray(q, dtype=float))
    data = mujoco.MjData(model)
    geoms = body_collision_geoms(model, bodies)
    arm = [model.joint(f"joint{i}").qposadr[0] for i in range(1, 8)]
    fingers = [model.joint(n).qposadr[0] for n in ("finger_joint1", "finger_joint2")]
    extra = {
        int(model.joint(n).qposadr[0]): np.broadcast_to(np.asarray(v, dtype=float), len(Q))
        for n, v in (joint_q or {}).items()
    }
    out = {name: np.full(len(Q), np.inf) for name in bodies}
    for k, qk in enumerate(Q):
        data.qpos[arm] = qk
        data.qpos[fingers] = finger_opening
        for adr, v in extra.items():
            data.qpos[adr] = v[k]
        mujoco.mj_kinematics(model, data)
        for name, gs in geoms.items():
            for g in gs:
                out[name][k] = min(out[name][k], geom_lowest_z(model, data, g))
    return out


@cache
def _hand_model(slip: bool) -> tuple[mujoco.MjModel, dict[str, np.ndarray]]:
    """The robot alone (rigid or slip variant), compiled once per process, and the slip hinges'
    axes in the hand frame (empty for the rigid model)."""
    model = panda_spec(slip=slip).compile()
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    R_WH = data.xmat[model.body("hand").id].reshape(3, 3)
    axes = {
        name: R_WH.T @ data.xaxis[model.joint(name).id]
        for name in SLIP_JOINTS
        if slip and name.endswith("pad_hinge")
    }
    return model, axes


def hand_lowest_z(plan: PivotPlan, every: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Lowest point of the hand and finger collision geoms at the planned pivot waypoints.

    The fingers stand at half the grasp width. In slip mode the pads turn with the object about
    the closing axis while the hand keeps its orientation, so each pad hinge is set to the object's
    planned rotation, :math:`\\phi_k = \\sigma(\\tau_k)\\, \\theta\\, (a_W \\cdot u)` with
    :math:`a_W` the hinge axis in world (parallel to :math:`\\pm u`).

    Args:
        plan: A pivot plan (rigid or slip).
        every: Use every k-th waypoint (the last one always).

    Returns:
        Waypoint indices (k,) and the lowest z at each, shape (k,) [m]. Waypoints are evenly
        spaced in time, so waypoint ``i`` of ``n`` is at ``i / (n - 1) * plan.duration`` [s].
    """
    if every < 1:
        raise ValueError(f"every must be at least 1, got {every}")
    q = plan.pivot_ik.q
    n = len(q)
    idx = np.unique(np.r_[np.arange(0, n, every), n - 1])
    model, hinge_axes_H = _hand_model(plan.mode == "slip")
    s = time_scaling(np.linspace(0.0, 1.0, n), plan.timing)[idx]
    R_WH = plan.X_WG_path[idx, :3, :3]  # the tcp site has the hand's orientation
    joint_q = {
        name: s * plan.screw.theta * ((R_WH @ a_H) @ plan.screw.u)
        for name, a_H in hinge_axes_H.items()
    }
    low = robot_lowest_points(model, q[idx], HAND_BODIES, 0.5 * plan.grasp.width, joint_q)
    return idx, np.min(np.stack(list(low.values())), axis=0)


def hand_clearance(
    plan: PivotPlan, table_z: float = TABLE_Z, every: int = CLEARANCE_EVERY
) -> float:
    """Smallest height of the hand and fingers above the table along the planned pivot [m].

    See :func:`hand_lowest_z`; about 3 ms per plan with the default ``every`` (21 of 60 waypoints;
    the first call in a process also compiles the robot model, about 0.04 s).
    """
    return float(hand_lowest_z(plan, every)[1].min() - table_z)


# --- The comparison ------------------------------------------------------------------------------


@dataclass(frozen=True)
class ModeStats:
    """One object class in one mode, over the paired poses.

    Attributes:
        object: Object kind.
        mode: Grasp model.
        trials: Paired poses of this class.
        successes: Poses that ended upright.
        success_rate: ``successes / trials``.
        ci95: Wilson 95% interval of the success rate, (low, high).
        plannable: Poses not labelled with a planning failure.
        plannable_fraction: ``plannable / trials``.
        executed: Poses whose pivot was executed (they carry the path statistics below).
        clearance_median_m: Median hand-to-table clearance of the executed pivots [m] (None: none).
        clearance_min_m: Smallest of them [m].
        clearance_end_median_m: Median clearance at the end of the pivot [m].
        wrist_rotation_median_deg: Median total rotation of joint 7 [deg].
        manipulability_median: Median over the executed pivots of each path's smallest index.
        failures: Failure label -> count.
    """

    object: str
    mode: str
    trials: int
    successes: int
    success_rate: float
    ci95: tuple[float, float]
    plannable: int
    plannable_fraction: float
    executed: int
    clearance_median_m: float | None
    clearance_min_m: float | None
    clearance_end_median_m: float | None
    wrist_rotation_median_deg: float | None
    manipulability_median: float | None
    failures: dict[str, int] = field(default_factory=dict)


@dataclass(frozen=True)
class Comparison:
    """The comparison of two grasp models over the same poses.

    Attributes:
        modes: The two modes, e.g. ``("rigid", "slip")``.
        stats: One entry per object class and mode, classes in ``OBJECT_KINDS`` order.
        only: Mode -> poses ``(seed, scene, object_index, object)`` that only this mode solves.
        pairs: Number of paired poses.
        unpaired: Rows left out because the other mode has no row for their pose.
    """

    modes: tuple[str, str]
    stats: tuple[ModeStats, ...]
    only: dict[str, tuple[tuple[int, int, int, str], ...]]
    pairs: int
    unpaired: int

    def get(self, kind: str, mode: str) -> ModeStats:
        """The statistics of one object class in one mode."""
        for s in self.stats:
            if s.object == kind and s.mode == mode:
                return s
        raise KeyError(f"no statistics for ({kind!r}, {mode!r})")


def is_plannable(row: Mapping[str, Any]) -> bool:
    """Whether a row's pose could be planned: no planning failure label, and an ``error`` only
    counts as planned when the pivot was executed (its path statistics are in the row)."""
    failure = row.get("failure") or ""
    if failure == "error":
        return row.get("manipulability_min") is not None
    return failure not in PLANNING_FAILURES


def pose_key(row: Mapping[str, Any]) -> PoseKey:
    """The pose a row belongs to: ``(seed, scene, object_index)``."""
    return (int(row.get("seed", 0)), int(row["scene"]), int(row["object_index"]))


def paired_rows(
    rows: Sequence[Mapping[str, Any]], modes: Sequence[str] = PIVOT_MODES
) -> list[tuple[dict[str, Any], dict[str, Any]]]:
    """Rows of two modes joined pose for pose, sorted by ``(seed, scene, object_index)``.

    Args:
        rows: Rows of ``trials.jsonl`` (:func:`reorient.evaluation.read_rows`).
        modes: The two modes to pair, in the order of each returned tuple.

    Returns:
        ``(row_a, row_b)`` per pose present in both modes.

    Raises:
        ValueError: If ``modes`` is not two known modes, the rows hold fewer than both of them,
            no pose is in both, a pose appears twice in a mode, or a pair's object kinds differ.
    """
    a, b = _check_modes(rows, modes)
    by_mode: dict[str, dict[PoseKey, dict[str, Any]]] = {a: {}, b: {}}
    for r in rows:
        if r["mode"] in by_mode:
            key = pose_key(r)
            if key in by_mode[r["mode"]]:
                raise ValueError(f"pose {key} appears twice in mode {r['mode']!r}")
            by_mode[r["mode"]][key] = dict(r)
    keys = sorted(set(by_mode[a]) & set(by_mode[b]))
    if not keys:
        raise ValueError(f"no pose has rows in both modes {a!r} and {b!r}")
    pairs = []
    for key in keys:
        ra, rb = by_mode[a][key], by_mode[b][key]
        if ra["object"] != rb["object"]:
            raise ValueError(
                f"pose {key}: object {ra['object']!r} in {a!r} but {rb['object']!r} in {b!r}; "
                "were the two modes run with the same --objects and --seed?"
            )
        pairs.append((ra, rb))
    return pairs


def _check_modes(rows: Sequence[Mapping[str, Any]], modes: Sequence[str]) -> tuple[str, str]:
    modes = tuple(modes)
    if len(modes) != 2 or modes[0] == modes[1] or any(m not in PIVOT_MODES for m in modes):
        raise ValueError(f"modes must be two different modes of {PIVOT_MODES}, got {modes}")
    present = sorted({r["mode"] for r in rows})
    missing = [m for m in modes if m not in present]
    if missing:
        raise ValueError(
            f"the rows hold mode(s) {present} but not {missing}; the comparison needs both "
            f"{modes[0]!r} and {modes[1]!r} on the same scenes (evaluate --mode both)"
        )
    return modes[0], modes[1]


def _values(rows: Sequence[Mapping[str, Any]], key: str) -> list[float]:
    return [float(r[key]) for r in rows if r.get(key) is not None]


def _median(vals: list[float]) -> float | None:
    return float(np.median(vals)) if vals else None


def _mode_stats(kind: str, mode: str, sel: Sequence[Mapping[str, Any]]) -> ModeStats:
    n = len(sel)
    k = sum(bool(r["success"]) for r in sel)
    planned = sum(is_plannable(r) for r in sel)
    clear = _values(sel, "hand_clearance_m")
    failures: dict[str, int] = {}
    for r in sel:
        if not r["success"]:
            failures[r["failure"]] = failures.get(r["failure"], 0) + 1
    return ModeStats(
        object=kind,
        mode=mode,
        trials=n,
        successes=k,
        success_rate=k / n,
        ci95=wilson_interval(k, n),
        plannable=planned,
        plannable_fraction=planned / n,
        executed=sum(r.get("manipulability_min") is not None for r in sel),
        clearance_median_m=_median(clear),
        clearance_min_m=min(clear) if clear else None,
        clearance_end_median_m=_median(_values(sel, "hand_clearance_end_m")),
        wrist_rotation_median_deg=_median(_values(sel, "wrist_rotation_deg")),
        manipulability_median=_median(_values(sel, "manipulability_min")),
        failures=dict(sorted(failures.items())),
    )


def compare_modes(
    rows: Sequence[Mapping[str, Any]], modes: Sequence[str] = PIVOT_MODES
) -> Comparison:
    """Compare two grasp models on the poses both were run on (see the module docstring).

    Args:
        rows: Rows of a ``--mode both`` evaluation (:func:`reorient.evaluation.read_rows`).
        modes: The two modes, e.g. ``("rigid", "slip")``.

    Raises:
        ValueError: As :func:`paired_rows`, e.g. for rows that hold only one mode.
    """
    pairs = paired_rows(rows, modes)
    a, b = _check_modes(rows, modes)
    mine = sum(r["mode"] in (a, b) for r in rows)
    kinds = [k for k in OBJECT_KINDS if any(ra["object"] == k for ra, _ in pairs)]
    stats = []
    for kind in kinds:
        sel = [p for p in pairs if p[0]["object"] == kind]
        for j, mode in enumerate((a, b)):
            stats.append(_mode_stats(kind, mode, [p[j] for p in sel]))
    only: dict[str, tuple[tuple[int, int, int, str], ...]] = {}
    for j, mode in enumerate((a, b)):
        only[mode] = tuple(
            (*pose_key(p[j]), p[j]["object"])
            for p in pairs
            if p[j]["success"] and not p[1 - j]["success"]
        )
    return Comparison((a, b), tuple(stats), only, len(pairs), mine - 2 * len(pairs))


def _fmt(x: float | None, scale: float = 1.0, digits: int = 1) -> str:
    return "-" if x is None else f"{scale * x:.{digits}f}"


def format_comparison(cmp: Comparison, max_poses: int = 12) -> str:
    """A plain-text table of a comparison, then the poses only one mode solves.

    Columns: paired poses, success rate and its Wilson 95% interval, plannable fraction, executed
    pivots, hand clearance over the executed pivots (median, minimum, median at the end of the
    pivot) [mm], median wrist (joint 7) rotation [deg], median of each path's smallest
    manipulability, failures. Poses are listed as ``scene/object_index kind`` (at most
    ``max_poses`` per mode, then a count).
    """
    lines = [
        f"{'object':9} {'mode':6} {'poses':>5} {'success':>7} {'95% CI':>14} {'plannable':>9} "
        f"{'exec':>4}  {'clearance [mm]':>17} {'wrist':>6} {'manip':>6}  failures",
        f"{'':9} {'':6} {'':>5} {'':>7} {'':>14} {'':>9} {'':>4}  {'med':>5} {'min':>5} "
        f"{'end':>5} {'[deg]':>6} {'min':>6}",
    ]
    for s in cmp.stats:
        lo, hi = s.ci95
        fails = ", ".join(f"{k} {v}" for k, v in s.failures.items()) or "-"
        lines.append(
            f"{s.object:9} {s.mode:6} {s.trials:5d} {100 * s.success_rate:6.1f}% "
            f"[{100 * lo:5.1f}, {100 * hi:5.1f}] {100 * s.plannable_fraction:8.1f}% "
            f"{s.executed:4d}  {_fmt(s.clearance_median_m, 1e3):>5} "
            f"{_fmt(s.clearance_min_m, 1e3):>5} {_fmt(s.clearance_end_median_m, 1e3):>5} "
            f"{_fmt(s.wrist_rotation_median_deg):>6} "
            f"{_fmt(s.manipulability_median, 1.0, 3):>6}  {fails}"
        )
    unpaired = f", {cmp.unpaired} unpaired rows left out" if cmp.unpaired else ""
    lines.append(f"{cmp.pairs} paired poses{unpaired}")
    for mode in cmp.modes:
        poses = cmp.only[mode]
        listed = ", ".join(f"{sc}/{i} {kind}" for _, sc, i, kind in poses[:max_poses])
        more = f", ... ({len(poses) - max_poses} more)" if len(poses) > max_poses else ""
        lines.append(f"only {mode} solves {len(poses)}: {listed or '-'}{more}")
    return "\n".join(lines)


def scene_objects(rows: Sequence[Mapping[str, Any]]) -> dict[PoseKey, PlacedObject]:
    """The object and initial pose of every pose in ``rows``, drawn again from its seed.

    Scene ``i`` of a run with seed ``S`` is ``sample_scene(kinds, scene_rng(S, i))`` with the
    scene's object kinds in ``object_index`` order, so the rows alone give back the object's
    dimensions and its pose before settling (random scenes only, not a ``--scene-file`` run).

    Raises:
        ValueError: If a scene's object indices are not ``0..k-1`` or its labels do not match
            the redrawn objects (the rows come from another sampler or a scene file).
    """
    scenes: dict[tuple[int, int], dict[int, Mapping[str, Any]]] = {}
    for r in rows:
        seed, scene, index = pose_key(r)
        scenes.setdefault((seed, scene), {})[index] = r
    out: dict[PoseKey, PlacedObject] = {}
    for (seed, scene), by_index in sorted(scenes.items()):
        if sorted(by_index) != list(range(len(by_index))):
            raise ValueError(f"scene {scene}: object indices {sorted(by_index)} are not 0..k-1")
        kinds = [by_index[i]["object"] for i in range(len(by_index))]
        placed = sample_scene(kinds, scene_rng(seed, scene))
        for i, p in enumerate(placed):
            label = by_index[i].get("label")
            if label is not None and label != p.spec.label():
                raise ValueError(
                    f"scene {scene} object {i}: row says {label!r}, seed gives {p.spec.label()!r}"
                )
            out[(seed, scene, i)] = p
    return out


__all__ = [
    "CLEARANCE_EVERY",
    "DISTAL_BODIES",
    "HAND_BODIES",
    "PLANNING_FAILURES",
    "Comparison",
    "ModeStats",
    "body_collision_geoms",
    "compare_modes",
    "format_comparison",
    "geom_lowest_z",
    "hand_clearance",
    "hand_lowest_z",
    "is_plannable",
    "paired_rows",
    "pose_key",
    "robot_lowest_points",
    "scene_objects",
]
