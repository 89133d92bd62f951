"""Executing joint trajectories in MuJoCo through the Panda's position servos.

The arm actuators are position servos, ``tau = kp (ctrl - q) - kv qdot``, so a plain position
command lags by ``kv / kp = 0.1 s``. Commanding ``ctrl = q_ref + (kv / kp) qdot_ref`` turns them
into a PD tracker, ``tau = kp (q_ref - q) + kv (qdot_ref - qdot)``, which removes that lag (see
docs/history.md, Servo feed-forward). The gripper is closed and opened with ramps, since a step
close drives the fingers into the object (see docs/history.md, Gripper ramps).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from time import perf_counter

import mujoco
import numpy as np

from reorient.planning.motion import JointTrajectory
from reorient.rollout.judge import PLAN_REST_ANG_SPEED, PLAN_REST_SPEED
from reorient.sim.panda import (
    FINGER_OPEN,
    GRIPPER_CLOSED,
    GRIPPER_OPEN,
    commanded_opening,
    finger_qpos_adr,
    gripper_command,
)
from reorient.sim.scene import Scene

#: Gripper ramp duration [s] (closing or opening the fingers over their full stroke, 0.1 m/s per
#: finger) and the settle time after a close, for the grip to build up (an open needs none: the
#: retreat backs the fingers away from the object).
GRIPPER_RAMP = 0.4
GRIPPER_SETTLE = 0.2

StepCallback = Callable[[mujoco.MjData], None]


@dataclass
class Trace:
    """Poses sampled while executing, for metrics and plots.

    Attributes:
        t: Simulation times [s], shape (k,).
        X_WG: Actual tcp poses, shape (k, 4, 4).
        X_WO: Actual poses of the watched object, shape (k, 4, 4) (empty if none watched).
    """

    t: list[float] = field(default_factory=list)
    X_WG: list[np.ndarray] = field(default_factory=list)
    X_WO: list[np.ndarray] = field(default_factory=list)

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The trace as arrays ``(t, X_WG, X_WO)``."""
        return np.array(self.t), np.array(self.X_WG), np.array(self.X_WO)


def _index(ids: np.ndarray) -> slice | np.ndarray:
    """``ids`` as a slice when they are consecutive and ascending (a cheap contiguous write into
    ``data.ctrl``), else the index array itself."""
    ids = np.asarray(ids, dtype=int)
    if len(ids) and np.array_equal(ids, np.arange(ids[0], ids[0] + len(ids))):
        return slice(int(ids[0]), int(ids[0]) + len(ids))
    return ids


class Controller:
    """Steps a scene while tracking joint trajectories and driving the gripper.

    Every physics step commands ``ctrl = q_ref + (kv / kp) qd_ref`` to the arm servos (plain
    ``q_ref`` while holding) and the current gripper command. The loops precompute the commands
    of a whole trajectory; while holding with no callbacks the reference does not change, so the
    steps between two trace samples run as one ``mj_step(..., nstep=k)`` call, which is the same
    physics as k single steps.

    Args:
        scene: The scene.
        data: Its data, stepped in place.
        callbacks: Functions called after every physics step (Rerun logging, video frames).
    """

    def __init__(
        self, scene: Scene, data: mujoco.MjData, callbacks: list[StepCallback] | None = None
    ) -> None:
        self.scene = scene
        self.data = data
        self.callbacks: list[StepCallback] = list(callbacks or [])
        m = scene.model
        ids = scene.arm_actuator_ids
        # kv / kp per arm servo, from the model (biasprm = [0, -kp, -kv]).
        self.feedforward = m.actuator_biasprm[ids, 2] / m.actuator_biasprm[ids, 1]
        self.gripper_ctrl = float(data.ctrl[scene.gripper_actuator_id])
        self.q_hold = scene.arm_q(data)
        self.steps = 0
        #: Wall time spent inside ``mj_step`` and in the per-step callbacks [s].
        self.step_s = 0.0
        self.callback_s = 0.0
        self._arm = _index(ids)
        self._gripper = int(scene.gripper_actuator_id)

    @property
    def dt(self) -> float:
        """Physics timestep [s]."""
        return float(self.scene.model.opt.timestep)

    def step(self, q_ref: np.ndarray, qd_ref: np.ndarray | None = None) -> None:
        """One physics step toward ``q_ref`` [rad] with velocity feed-forward ``qd_ref``."""
        d = self.data
        ctrl = d.ctrl
        ctrl[self._arm] = q_ref if qd_ref is None else q_ref + self.feedforward * qd_ref
        ctrl[self._gripper] = self.gripper_ctrl
        t0 = perf_counter()
        mujoco.mj_step(self.scene.model, d)
        t1 = perf_counter()
        self.steps += 1
        for callback in self.callbacks:
            callback(d)
        self.step_s += t1 - t0
        self.callback_s += perf_counter() - t1

    def _run(
        self,
        arm: np.ndarray,
        sample: np.ndarray,
        trace: Trace,
        watch: int | None,
        gripper: list[float] | None = None,
    ) -> None:
        """Step once per row of ``arm`` (arm commands, (n, 7) or (1, 7) for a constant one).

        Args:
            arm: Arm commands per step, shape (n, 7); one row is repeated for ``len(sample)``
                steps.
            sample: Whether to trace after each step, shape (n,) of bool.
            trace: Where samples go.
            watch: Object index to trace, or None.
            gripper: Gripper command per step (sets ``gripper_ctrl``), or None to keep it.
        """
        m, d = self.scene.model, self.data
        ctrl, a, g = d.ctrl, self._arm, self._gripper
        step, callbacks = mujoco.mj_step, self.callbacks
        n = len(sample)
        if len(arm) == 1 and gripper is None and not callbacks:
            # Constant reference, nothing to call per step: run the steps between two samples as
            # one mj_step call (ctrl is written once; nothing else writes it in between).
            ctrl[a] = arm[0]
            ctrl[g] = self.gripper_ctrl
            done = 0
            for after in (np.flatnonzero(sample) + 1).tolist():  # steps done at each sample
                t0 = perf_counter()
                step(m, d, after - done)
                self.step_s += perf_counter() - t0
                done = after
                self._sample(trace, watch)
            if n > done:
                t0 = perf_counter()
                step(m, d, n - done)
                self.step_s += perf_counter() - t0
            self.steps += n
            return
        constant = len(arm) == 1
        for k in range(n):
            ctrl[a] = arm[0] if constant else arm[k]
            if gripper is not None:
                self.gripper_ctrl = gripper[k]
            ctrl[g] = self.gripper_ctrl
            t0 = perf_counter()
            step(m, d)
            t1 = perf_counter()
            self.steps += 1
            for callback in callbacks:
                callback(d)
            self.step_s += t1 - t0
            self.callback_s += perf_counter() - t1
            if sample[k]:
                self._sample(trace, watch)

    def follow(
        self, traj: JointTrajectory, watch: int | None = None, trace_every: int = 10
    ) -> Trace:
        """Track a trajectory sampled at the physics timestep; hold its last point afterwards.

        Args:
            traj: The trajectory (``t`` spaced by the model timestep).
            watch: Object index whose pose to trace, or None.
            trace_every: Trace every k-th step.
        """
        trace = Trace()
        n = len(traj.t)
        sample = np.arange(n) % trace_every == 0
        sample[-1] = True
        self._run(traj.q + self.feedforward * traj.qd, sample, trace, watch)
        self.q_hold = traj.q[-1].copy()
        return trace

    def hold(self, duration: float, watch: int | None = None, trace_every: int = 10) -> Trace:
        """Hold the arm at its last commanded configuration for ``duration`` [s]."""
        trace = Trace()
        n = round(duration / self.dt)
        self._run(self.q_hold[None], np.arange(n) % trace_every == 0, trace, watch)
        return trace

    def gripper(self, close: bool, watch: int | None = None, opening: float = FINGER_OPEN) -> Trace:
        """Ramp the gripper command closed (or open to ``opening`` per finger [m]) at the rate
        of a full stroke in ``GRIPPER_RAMP``; after a close, let it settle.

        A close ramps from the current command (open) over the rest of the stroke, so the
        fingers meet the object at that rate and the grip builds up gradually. An open starts
        from where the fingers are, not from the closed command: the squeeze is released at once
        and no time is spent ramping the command through the part of the stroke the object
        fills. An open to less than the fingers' opening narrows them (before a descent, to the
        plan's opening).
        """
        end = GRIPPER_CLOSED if close else gripper_command(opening)
        start = self.gripper_ctrl
        if not close:
            start = max(start, gripper_command(0.5 * self.finger_opening()))
        fraction = abs(end - start) / abs(GRIPPER_OPEN - GRIPPER_CLOSED)
        n = max(1, round(fraction * GRIPPER_RAMP / self.dt))
        trace = Trace()
        ramp = [start + (end - start) * (k + 1) / n for k in range(n)]
        self._run(self.q_hold[None], np.arange(n) % 10 == 0, trace, watch, gripper=ramp)
        self.gripper_ctrl = end
        if close:
            self.hold(GRIPPER_SETTLE)
        return trace

    def commanded_opening(self) -> float:
        """Each finger's opening [m] the gripper command holds (what the fingers settle to with
        nothing between them)."""
        return commanded_opening(self.gripper_ctrl)

    def finger_opening(self) -> float:
        """Sum of the two finger joints' positions [m] (``2 * FINGER_OPEN`` fully open)."""
        return float(self.data.qpos[finger_qpos_adr(self.scene.model)].sum())

    def _sample(self, trace: Trace, watch: int | None) -> None:
        trace.t.append(float(self.data.time))
        trace.X_WG.append(self.scene.tcp_pose(self.data))
        if watch is not None:
            trace.X_WO.append(self.scene.object_pose(self.data, watch))


def settle(
    scene: Scene,
    data: mujoco.MjData,
    max_time: float = 3.0,
    min_time: float = 0.3,
    lin_tol: float = PLAN_REST_SPEED,
    ang_tol: float = PLAN_REST_ANG_SPEED,
) -> float:
    """Step the scene, arm held by its servos, until every object is at rest.

    Args:
        scene: The scene.
        data: Its data; modified in place.
        max_time: Give up after this much simulated time [s].
        min_time: Always simulate at least this long [s].
        lin_tol: Rest threshold on each object's speed [m/s].
        ang_tol: Rest threshold on each object's angular speed [rad/s].

    Returns:
        The simulated time [s].
    """
    m = scene.model
    data.ctrl[scene.arm_actuator_ids] = data.qpos[scene.arm_qpos_adr]
    t0 = data.time
    while data.time - t0 < max_time:
        mujoco.mj_step(m, data)
        if data.time - t0 < min_time:
            continue
        speeds = [scene.object_velocity(data, i) for i in range(len(scene.objects))]
        if all(np.linalg.norm(v) < lin_tol and np.linalg.norm(w) < ang_tol for v, w in speeds):
            break
    return float(data.time - t0)
