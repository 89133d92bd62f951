"""One object's motion exported for a real arm, and replayed open-loop in simulation.

:func:`export_plan` plans the handling of one object of a scene as a rollout would (the scene
settled, the object at rest, its pivot planned from there, the approach from where the arm
stands) and writes every motion as joint positions at the robot's 1 kHz command rate, with the
gripper's commands between them, the object poses the plan expects, the frames it is written in,
and each motion's check against the Panda's published limits
(:func:`reorient.planning.limits.validate`). :func:`replay_plan` builds the scene again and
executes the file's commands open-loop, nothing planned again, then judges the object as a
rollout judges it (:func:`reorient.rollout.judge.judge`).

The format (``FORMAT``, a JSON object; ``docs/real_robot.md`` gives its schema): ``format``,
``robot``, ``frames``, ``command_dt_s``, ``scene`` (the scene-file entry of the scene, so that a
replay builds the same), ``object_index``, ``mode``, ``segments`` in order, each either
``{"name", "type": "joint", "q": [[7 joint positions, rad] every command_dt_s], "duration_s"}``
or ``{"name", "type": "gripper", "action": "grasp" | "open", "width_m", "speed_m_s",
"force_n"}``, ``expected`` (``X_WO_start``, ``X_WO_goal``: 4 x 4 object poses in the base
frame, and the pivot's ``object_path`` with its times), and ``limits`` (the limit values and each
joint segment's ``ok``, ``worst`` and ratios).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from reorient.planning.analytic_ik import D_FLANGE, X_FLANGE_TCP
from reorient.planning.ik import PandaIK
from reorient.planning.limits import (
    CARTESIAN_ROTATION_LIMITS,
    CARTESIAN_TRANSLATION_LIMITS,
    COMMAND_DT,
    PANDA_ACCELERATION_LIMITS,
    PANDA_JERK_LIMITS,
    PANDA_POSITION_MAX,
    PANDA_POSITION_MIN,
    PANDA_TORQUE_LIMITS,
    PANDA_TORQUE_RATE_LIMITS,
    PANDA_VELOCITY_LIMITS,
    resample,
    validate,
)
from reorient.planning.motion import (
    CollisionChecker,
    JointTrajectory,
    plan_rrtconnect,
    time_parameterize,
)
from reorient.planning.pivot import PIVOT_MODES, PlanningFailure, dense_trajectory, plan_pivot
from reorient.rollout.controller import GRIPPER_RAMP, Controller, settle
from reorient.rollout.episode import FINAL_HOLD
from reorient.rollout.judge import TrialMetrics, judge
from reorient.rollout.moves import RRT_TIMEOUT, wait_for_rest
from reorient.sim.panda import FINGER_OPEN, GRIPPER_GAIN
from reorient.sim.sampling import PlacedObject
from reorient.sim.scene import Scene, build_scene
from reorient.sim.scene_file import parse_scenes, scene_to_dict

#: The format's name and version, the file's ``format``.
FORMAT = "reorient-plan/1"


def _build(placed: list[PlacedObject], mode: str) -> tuple[Scene, Any, Controller]:
    """The scene built, settled and at rest, as a rollout starts it."""
    scene = build_scene([p.spec for p in placed], [p.X_WO for p in placed], slip=mode == "slip")
    data = scene.make_data()
    settle(scene, data)
    ctrl = Controller(scene, data)
    wait_for_rest(scene, ctrl, range(len(placed)))
    return scene, data, ctrl


def _limits_json(q: np.ndarray, scene: Scene) -> dict[str, Any]:
    report = validate(q, scene.model, scene.arm_dof_adr)
    return {"ok": report.ok, "worst": report.worst,
            "ratios": {k: round(v, 4) for k, v in report.ratios.items()}}  # fmt: skip


def _pose(X: np.ndarray) -> list[list[float]]:
    return [[round(float(v), 7) for v in row] for row in X]


def export_plan(
    placed: list[PlacedObject],
    index: int,
    mode: str = "slip",
    seed: int = 0,
    ik: PandaIK | None = None,
) -> dict[str, Any]:
    """The plan of object ``index`` of the scene ``placed`` in the format of the module docstring.

    Raises:
        PlanningFailure: If no plan or approach is found (the label and detail of a rollout's).
        ValueError: For an unknown mode or an index out of range.
    """
    if mode not in PIVOT_MODES:
        raise ValueError(f"Unknown mode {mode!r}; valid modes: {PIVOT_MODES}")
    if not 0 <= index < len(placed):
        raise ValueError(f"object index {index} is out of range: the scene has {len(placed)}")
    ik = ik or PandaIK()
    scene, data, ctrl = _build(placed, mode)
    wait_for_rest(scene, ctrl, [index])
    checker = CollisionChecker(scene, data)
    plan = plan_pivot(
        scene.objects[index], scene.object_pose(data, index), index, ik, scene.arm_q(data),
        scene.table_z, mode=mode, checker=checker,
    )  # fmt: skip
    # As a rollout: the fingers open only as wide as the grasp needs, the approach checked so.
    path = plan_rrtconnect(
        checker, scene.arm_q(data), plan.q_pregrasp, RRT_TIMEOUT, seed,
        gripper_opening=plan.opening,
    )  # fmt: skip
    if path is None:
        raise PlanningFailure("plan", f"approach: RRTConnect found no path in {RRT_TIMEOUT} s")
    motions = {
        "approach": time_parameterize(path, COMMAND_DT),
        "descent": dense_trajectory(plan.descent, plan.descent_duration, COMMAND_DT),
        "pivot": plan.pivot_trajectory(COMMAND_DT),
        "retreat": dense_trajectory(plan.retreat, plan.retreat_duration, COMMAND_DT),
    }
    stream = {k: resample(m.t, m.q, m.qd) for k, m in motions.items()}
    segments = _segments(stream, float(plan.grasp.width), float(plan.opening))
    t_path = np.linspace(0.0, plan.duration, len(plan.X_WO_path))
    return {
        "format": FORMAT,
        "robot": "Franka Emika Panda (MuJoCo Menagerie model), joints 1-7",
        "frames": {
            "base": "world: the robot base's origin on the table top, z up (docs/conventions.md)",
            "flange": {"parent": "link7", "offset_m": D_FLANGE},
            "tcp": {"parent": "flange", "X_flange_tcp": _pose(X_FLANGE_TCP)},
        },
        "command_dt_s": COMMAND_DT,
        "scene": scene_to_dict(placed),
        "object_index": index,
        "mode": mode,
        "segments": segments,
        "expected": {
            "X_WO_start": _pose(plan.X_WO_start),
            "X_WO_goal": _pose(plan.X_WO_goal),
            "object_path": {
                "t_s": [round(float(t), 6) for t in t_path],
                "X_WO": [_pose(X) for X in plan.X_WO_path],
            },
        },
        "limits": {
            "values": {
                "position_min_rad": PANDA_POSITION_MIN.tolist(),
                "position_max_rad": PANDA_POSITION_MAX.tolist(),
                "velocity_rad_s": PANDA_VELOCITY_LIMITS.tolist(),
                "acceleration_rad_s2": PANDA_ACCELERATION_LIMITS.tolist(),
                "jerk_rad_s3": PANDA_JERK_LIMITS.tolist(),
                "torque_nm": PANDA_TORQUE_LIMITS.tolist(),
                "torque_rate_nm_s": PANDA_TORQUE_RATE_LIMITS.tolist(),
                "flange_translation_v_a_j": list(CARTESIAN_TRANSLATION_LIMITS),
                "flange_rotation_v_a_j": list(CARTESIAN_ROTATION_LIMITS),
            },
            "segments": {k: _limits_json(q, scene) for k, q in stream.items()},
        },
    }


def _segments(stream: dict[str, np.ndarray], width: float, opening: float) -> list[dict[str, Any]]:
    """The file's segments: the gripper opened to the plan's ``opening`` per finger [m], the
    joint motions at the command rate, the grasp of an object ``width`` [m] wide after the
    descent and the opening to the plan's again after the pivot."""
    grip = {"type": "gripper", "width_m": round(width, 6),
            "speed_m_s": round(2.0 * FINGER_OPEN / GRIPPER_RAMP, 4)}  # fmt: skip
    segments: list[dict[str, Any]] = []
    for name in ("open", "approach", "descent", "close", "pivot", "release", "retreat"):
        if name == "close":
            # The simulated servo's pull with the pads on the object (its command closed).
            segments.append({"name": name, **grip, "action": "grasp",
                             "force_n": round(GRIPPER_GAIN * 0.5 * width, 2)})  # fmt: skip
        elif name in ("open", "release"):
            segments.append({"name": name, **grip, "action": "open", "force_n": 0.0,
                             "width_m": round(2.0 * opening, 6)})  # fmt: skip
        else:
            q = stream[name]
            segments.append({
                "name": name, "type": "joint", "duration_s": round((len(q) - 1) * COMMAND_DT, 6),
                "q": [[round(float(v), 7) for v in row] for row in q],
            })  # fmt: skip
    return segments


def write_plan(plan: dict[str, Any], path: str | Path) -> None:
    """Write an exported plan as JSON."""
    Path(path).write_text(json.dumps(plan, separators=(",", ":")) + "\n")


def load_plan(path: str | Path) -> dict[str, Any]:
    """Read a plan written by :func:`write_plan`, checking its format.

    Raises:
        ValueError: If the file is not a plan of this format.
    """
    try:
        plan = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise ValueError(f"{path}: cannot read a plan ({err})") from None
    if not isinstance(plan, dict) or plan.get("format") != FORMAT:
        got = plan.get("format") if isinstance(plan, dict) else type(plan).__name__
        raise ValueError(f"{path}: not a {FORMAT} plan (format {got!r})")
    return plan


def _at_physics_rate(q: np.ndarray, command_dt: float, dt: float) -> JointTrajectory:
    """The command stream ``q`` (n, 7) every ``command_dt`` resampled every ``dt`` (the
    controller's step), velocities by central differences."""
    t = np.arange(len(q)) * command_dt
    qd = np.gradient(q, command_dt, axis=0) if len(q) > 1 else np.zeros_like(q)
    qd[0], qd[-1] = 0.0, 0.0  # a motion starts and ends at rest
    out = resample(t, q, qd, dt)
    t_out = np.arange(len(out)) * dt
    return JointTrajectory(t_out, out, np.gradient(out, dt, axis=0) if len(out) > 1 else out * 0)


def replay_plan(plan: dict[str, Any]) -> TrialMetrics:
    """Execute an exported plan open-loop in the scene it was made in and judge its object
    (after ``FINAL_HOLD``) against the plan's expected goal."""
    placed = parse_scenes({"scenes": [plan["scene"]]}, "plan")[0]
    i, mode = int(plan["object_index"]), str(plan["mode"])
    scene, data, ctrl = _build(placed, mode)
    wait_for_rest(scene, ctrl, [i])
    X_initial = scene.object_pose(data, i)
    dt = float(plan["command_dt_s"])
    for seg in plan["segments"]:
        if seg["type"] == "joint":
            ctrl.follow(_at_physics_rate(np.asarray(seg["q"], dtype=float), dt, ctrl.dt))
        elif seg["action"] == "grasp":
            ctrl.gripper(close=True)
        else:  # opened to the file's width (both fingers)
            ctrl.gripper(close=False, opening=0.5 * float(seg["width_m"]))
    ctrl.hold(FINAL_HOLD)
    return judge(scene, data, i, np.asarray(plan["expected"]["X_WO_goal"]), X_initial)
