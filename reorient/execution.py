"""Executing joint trajectories in MuJoCo through the Panda's position servos.

The arm actuators are position servos, ``tau = kp (ctrl - q) - kv qdot``, so a plain position
command lags by ``kv / kp = 0.1 s``. Commanding ``ctrl = q_ref + (kv / kp) qdot_ref`` turns them
into a PD tracker, ``tau = kp (q_ref - q) + kv (qdot_ref - qdot)``, which brought tracking error to
about 0.2 mm in a prototype (``shared/FACTS.md``). The gripper is closed and opened with ramps
(a step close drove the fingers 11 mm into the object).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import mujoco
import numpy as np

from reorient.planning import JointTrajectory
from reorient.scene import GRIPPER_CLOSED, GRIPPER_OPEN, Scene

#: Gripper ramp duration [s] and the settle time after it.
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


class Controller:
    """Steps a scene while tracking joint trajectories and driving the gripper.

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

    @property
    def dt(self) -> float:
        """Physics timestep [s]."""
        return float(self.scene.model.opt.timestep)

    def step(self, q_ref: np.ndarray, qd_ref: np.ndarray | None = None) -> None:
        """One physics step toward ``q_ref`` [rad] with velocity feed-forward ``qd_ref``."""
        d = self.data
        ctrl = q_ref if qd_ref is None else q_ref + self.feedforward * qd_ref
        d.ctrl[self.scene.arm_actuator_ids] = ctrl
        d.ctrl[self.scene.gripper_actuator_id] = self.gripper_ctrl
        mujoco.mj_step(self.scene.model, d)
        self.steps += 1
        for callback in self.callbacks:
            callback(d)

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
        for k in range(len(traj.t)):
            self.step(traj.q[k], traj.qd[k])
            if k % trace_every == 0 or k == len(traj.t) - 1:
                self._sample(trace, watch)
        self.q_hold = traj.q[-1].copy()
        return trace

    def hold(self, duration: float, watch: int | None = None, trace_every: int = 10) -> Trace:
        """Hold the arm at its last commanded configuration for ``duration`` [s]."""
        trace = Trace()
        for k in range(round(duration / self.dt)):
            self.step(self.q_hold)
            if k % trace_every == 0:
                self._sample(trace, watch)
        return trace

    def gripper(self, close: bool, watch: int | None = None) -> Trace:
        """Ramp the gripper closed (or open) over ``GRIPPER_RAMP``, then let it settle."""
        start = self.gripper_ctrl
        end = GRIPPER_CLOSED if close else GRIPPER_OPEN
        n = round(GRIPPER_RAMP / self.dt)
        trace = Trace()
        for k in range(n):
            self.gripper_ctrl = start + (end - start) * (k + 1) / n
            self.step(self.q_hold)
            if k % 10 == 0:
                self._sample(trace, watch)
        self.gripper_ctrl = end
        self.hold(GRIPPER_SETTLE)
        return trace

    def finger_opening(self) -> float:
        """Distance between the finger pads' slide positions [m] (0.08 fully open)."""
        q = self.data.qpos
        m = self.scene.model
        return float(
            q[m.joint("finger_joint1").qposadr[0]] + q[m.joint("finger_joint2").qposadr[0]]
        )

    def _sample(self, trace: Trace, watch: int | None) -> None:
        trace.t.append(float(self.data.time))
        trace.X_WG.append(self.scene.tcp_pose(self.data))
        if watch is not None:
            trace.X_WO.append(self.scene.object_pose(self.data, watch))
