"""The ``trials.jsonl`` row: one JSON object per object per scene, defined once.

:class:`TrialRow` names every key with its unit; :func:`trial_row` is the one place a row is
built (from an :class:`~reorient.rollout.results.ObjectResult`), and everything else reads rows
by these names. Floats are rounded to 6 decimals and a non-finite value is stored as ``null``.
The keys of an executed pivot's path (``grasp_drift_m`` ... ``hand_clearance_end_m``) are only
present when the pivot was executed.
"""

from __future__ import annotations

from typing import Any, TypedDict

import numpy as np

from reorient.rollout.results import EST_KEYS, ObjectResult
from reorient.sim.physics import Physics


class _RequiredRow(TypedDict):
    object: str  # object kind
    mode: str  # grasp model, "rigid" or "slip"
    object_index: int  # index of the object in its scene
    label: str  # e.g. "cuboid 0.056x0.047x0.103" (side lengths [m])
    edge: int  # OBB edge pivoted about, -1 if none
    theta_deg: float | None  # pivot angle [deg], null if none
    success: bool  # the final judgement (reorient.rollout.judge.judge)
    failure: str  # "" on success, else one of FAILURE_REASONS
    detail: str  # why it failed, in words
    tilt_deg: float | None  # final tilt from upright [deg]
    position_error_m: float | None  # distance of the final position to the planned one [m]
    yaw_error_deg: float | None  # yaw error against the planned orientation [deg]
    seed_score: float | None  # the seed report's pose-tracking score [0-100]
    plan_s: float  # wall time spent planning [s]
    sim_s: float  # simulated time spent on this object [s]
    wall_s: float  # wall time spent on this object [s]
    attempts: int  # times it was planned: 1 + retries after the other objects (0: not tried)
    grasps_tried: int  # grasps planned over all attempts (closing direction x pitch x edge)
    pushes: int  # pushes made to free its grasp of a neighbour (reorient.rollout.push)
    limits_ok: bool | None  # every executed motion within the Panda's limits (null: none)
    limit_worst: str | None  # the nearest limit, e.g. "jerk joint 6: 0.83 (pivot)"
    cycle_s: float | None  # the robot's simulated time, approach to retreat [s]; null if none
    disturbed_by: int | None  # handled when it moved after its check passed (-1: way home) or null
    initial_x_m: float  # object origin before anything moved, world x [m]
    initial_y_m: float  # ... world y [m]
    initial_heading_deg: float  # direction of its first upright axis in the table plane [deg]
    initial_tilt_deg: float  # its tilt from upright then [deg]
    initial_height_m: float  # its height as it lay then (vertical extent of its box) [m]
    # The smallest gap between its outline on the table and another object's then [m] (0:
    # touching; null: alone), outlines as the sampler's (reorient.geometry.footprint).
    initial_gap_m: float | None
    # Its resting pose in its pivot graph (reorient.geometry.stable), for the YCB scans beyond the
    # bottle (null for the others): index, resting probability, and the pivots its plan needs
    # (null: unreachable).
    initial_pose_index: int | None  # the nearest resting pose of the graph
    initial_pose_probability: float | None  # that pose's resting probability
    planned_pivots: int | None  # graspable pivots from it to upright (0: upright)
    pivots: int  # pivots executed
    scene: int  # scene index in the run
    seed: int  # run seed
    scene_wall_s: float  # wall time of the whole scene [s]
    # The scene's physics factors (reorient.sim.physics; nominal unless randomised or swept).
    rand_table_friction: float  # sliding friction of the table top
    rand_object_friction: float  # ... of the objects
    rand_pad_friction: float  # ... of the fingertip pads
    rand_mass_scale: float  # object masses x
    rand_size_scale: float  # cuboid and cylinder dimensions x (the bottle keeps its size)
    rand_hinge_damping: float  # slip joints' damping [N m s/rad]
    rand_hinge_frictionloss: float  # slip joints' dry friction [N m]
    rand_actuator_gain_scale: float  # arm servo stiffness x
    rand_gripper_force_scale: float  # gripper servo gain and force limit x
    rand_pose_noise_m: float  # std of the planner's position noise [m]
    rand_yaw_noise_deg: float  # std of the planner's yaw noise [deg]
    rand_timestep: float  # physics timestep [s]
    # Perception (reorient.perception.perceive): where the planner's poses came from, and with
    # depth the errors of the belief it last planned from (null with truth or if never seen).
    perception: str  # "truth" (the simulator's poses) or "depth" (the overhead camera)
    unknown: bool  # its kind not told to the robot (unknown:<kind>): planned from what it saw
    est_center_error_m: float | None  # horizontal distance of the box centres [m]
    est_yaw_error_deg: float | None  # heading of the longer horizontal side [deg]
    est_up_error_deg: float | None  # up axis (a bottle's cap direction) [deg]
    est_extent_error_m: float | None  # largest error of a side of the box [m]
    est_turn_error_deg: float | None  # orientation, the object's symmetry removed [deg]
    # An object with no model (planned from what the cameras saw, reorient.perception.hull):
    # the believed shape's volume over the object's, and how far the object reaches outside it
    # [m] (0: held); null for the others.
    seen_volume_ratio: float | None
    seen_outside_m: float | None
    perceived_success: bool | None  # the robot's own check after its pivot, on what it saw
    looks: int | None  # looks fused in that belief: 1 overhead, 2 with the wrist camera's


class TrialRow(_RequiredRow, total=False):
    """One row of ``trials.jsonl``; the keys below are present for an executed pivot only. Over
    the pivots of a longer plan they are the worst of any pivot (largest, lowest, smallest), the
    travels summed, ``hand_clearance_end_m`` the last pivot's, and ``pivot_drift_m`` each
    pivot's drift."""

    grasp_drift_m: float  # largest motion of the grasp point in the object frame [m]
    grasp_turn_deg: float  # largest turn of the object in the hand [deg]
    edge_slide_m: float  # largest motion of the pivot edge's midpoint on the table [m]
    min_tcp_height_m: float  # lowest tcp height along the pivot [m]
    manipulability_min: float  # smallest Yoshikawa index along the planned pivot
    wrist_rotation_deg: float  # travel of joint 7 along the pivot [deg]
    joint_travel_deg: float  # summed travel of the 7 joints along the pivot [deg]
    hand_clearance_m: float  # lowest point of hand and fingers above the table, planned [m]
    hand_clearance_end_m: float  # the same at the end of the pivot [m]
    pivot_drift_m: list[float]  # grasp_drift_m of each executed pivot, in order [m]


#: The keys of a scan's resting pose in its pivot graph (null for the other kinds).
STABLE_KEYS = ("initial_pose_index", "initial_pose_probability", "planned_pivots")
#: Every key a row can have: those of every row, then those of an executed pivot.
ROW_KEYS: tuple[str, ...] = tuple(
    dict.fromkeys((*_RequiredRow.__annotations__, *TrialRow.__annotations__))
)
#: Keys present only for an executed pivot.
PIVOT_KEYS: tuple[str, ...] = tuple(TrialRow.__optional_keys__)


def _num(x: Any) -> Any:
    if isinstance(x, list):
        return [_num(v) for v in x]
    if isinstance(x, (float, np.floating)):
        return None if not np.isfinite(x) else round(float(x), 6)
    if isinstance(x, np.integer):
        return int(x)
    return x


def trial_row(
    res: ObjectResult, scene: int, seed: int, scene_wall_s: float, physics: Physics | None = None
) -> TrialRow:
    """The row of one judged object of scene ``scene`` of a run with ``seed``, built with
    ``physics`` (None: the nominal ``Physics()``).

    Raises:
        ValueError: If the object has not been judged yet, or its extras hold a key that
            :class:`TrialRow` does not define.
    """
    m = res.metrics
    if m is None:
        raise ValueError(f"object {res.index} has not been judged; run_scene judges every object")
    unknown = sorted(set(res.extras) - set(ROW_KEYS))
    if unknown:
        raise ValueError(f"extras {unknown} are not TrialRow keys; add them to TrialRow first")
    row: dict[str, Any] = {
        "object": res.kind,
        "mode": res.mode,
        "object_index": res.index,
        "label": res.label,
        "edge": res.edge,
        "theta_deg": _num(res.theta_deg),
        "success": m.success,
        "failure": m.failure,
        "detail": res.detail,
        "tilt_deg": _num(m.tilt_deg),
        "position_error_m": _num(m.position_error_m),
        "yaw_error_deg": _num(m.yaw_error_deg),
        "seed_score": _num(m.seed_score),
        "plan_s": round(res.plan_s, 4),
        "sim_s": round(res.sim_s, 4),
        "wall_s": round(res.wall_s, 4),
        "attempts": res.attempts,
        "grasps_tried": res.grasps_tried,
        "pushes": res.pushes,
        "limits_ok": None if res.limit_ratio is None else bool(res.limit_ratio <= 1.0),
        "limit_worst": res.limit_worst,
        "cycle_s": None if res.cycle_s is None else round(res.cycle_s, 4),
        "disturbed_by": res.disturbed_by,
        **{k: _num(v) for k, v in res.extras.items() if k not in STABLE_KEYS},
        **{k: _num(res.extras.get(k)) for k in STABLE_KEYS},
        "pivots": res.pivots,
        "scene": scene,
        "seed": seed,
        "scene_wall_s": round(scene_wall_s, 4),
        **{k: _num(v) for k, v in (physics or Physics()).as_row().items()},
        "perception": res.perception,
        "unknown": res.unknown,
        **{k: _num(res.est_errors[k]) if k in res.est_errors else None for k in EST_KEYS},
        "perceived_success": res.perceived_success,
        "looks": None if res.belief is None else res.belief.looks,
    }
    return row  # type: ignore[return-value]
