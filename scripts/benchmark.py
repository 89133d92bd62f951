"""Benchmark the simulation and the planning stack: where a trial's wall time goes.

Prints, in one run:

1. the raw MuJoCo step rate of a three-object scene (``mujoco.mj_step`` alone), rigid and slip
   models, at rest after settling and while replaying the controls recorded during a trial (arm
   moving, objects grasped and in contact);
2. a trial's wall time split into planning (edges / screw / grasp, IK, collision checks,
   RRTConnect search and simplification, timing), simulation (``mj_step``), controller overhead,
   logging (a Rerun recording of one scene) and the rest, in seconds per scene and percent;
3. the ratio of trial wall time to its pure physics time, read two ways: wall time over the wall
   time spent inside ``mj_step`` for the same trial, and wall time over simulated time;
4. evaluation throughput (trials per minute, a trial being one object) for 1 and 2 workers, from
   :func:`reorient.evaluation.runner.evaluate` into a temporary folder.

The split of part 2 is non-invasive: the benchmark wraps module-level functions and methods with
timing wrappers where they are looked up (``reorient.rollout.episode.plan_rrtconnect``,
``reorient.planning.pivot.grasp_candidates``, ``reorient.planning.ik.PandaIK.solve_path``, ``mujoco.mj_step``, ...)
and restores them afterwards; nothing in the package changes. Time is attributed exclusively:
a wrapped call nested in another (IK inside pivot planning, collision checks inside RRTConnect)
is taken out of its parent, so the rows add up to the wall time, and "other" is what no wrapper
covered.

Usage::

    .venv/bin/python scripts/benchmark.py                     # defaults: 2-3 minutes on 2 cores
    .venv/bin/python scripts/benchmark.py --scenes 6 --mode slip --seed 1
    .venv/bin/python scripts/benchmark.py --sections steps,trial   # skip the evaluation part
"""

from __future__ import annotations

import argparse
import functools
import os
import platform
import sys
import tempfile
import time
from collections import defaultdict
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # as the tests and the evaluation workers run

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

import reorient  # noqa: E402
import reorient.planning.ik  # noqa: E402
import reorient.planning.motion  # noqa: E402
import reorient.planning.pivot  # noqa: E402
import reorient.rollout.controller  # noqa: E402
import reorient.rollout.episode  # noqa: E402
import reorient.rollout.judge  # noqa: E402
import reorient.rollout.recording  # noqa: E402
from reorient.evaluation.runner import evaluate  # noqa: E402
from reorient.geometry.objects import OBJECT_KINDS  # noqa: E402
from reorient.planning.ik import PandaIK  # noqa: E402
from reorient.planning.pivot import PIVOT_MODES  # noqa: E402
from reorient.rollout.controller import settle  # noqa: E402
from reorient.rollout.episode import run_scene  # noqa: E402
from reorient.sim.sampling import PlacedObject, sample_scene, scene_rng  # noqa: E402
from reorient.sim.scene import build_scene  # noqa: E402

SECTIONS = ("steps", "trial", "eval")
OTHER = "other"
#: Categories that absorb everything called inside them (drawing the OBB for a recording is
#: logging, not planning).
ABSORBING = ("logging (Rerun)",)
#: Row order of the wall-time table; categories not listed are appended.
ROWS = (
    "plan: edges / screw / grasp",
    "plan: IK",
    "plan: pivot collision checks",
    "plan: pivot (rest)",
    "plan: RRTConnect search",
    "plan: RRTConnect search collision checks",
    "plan: RRTConnect simplify",
    "plan: RRTConnect simplify collision checks",
    "plan: RRTConnect ends + direct line",
    "plan: RRTConnect ends + direct line collision checks",
    "plan: collision checker copy",
    "plan: timing (ruckig, splines)",
    "sim: mj_step",
    "controller overhead",
    "controller: pose sampling",
    "logging (Rerun)",
    "scene build",
    "settle (python)",
    "metrics / checks",
    OTHER,
)


def _seconds_fmt(x: float) -> str:
    return f"{x:8.3f}"


# --------------------------------------------------------------------------------------------
# Machine
# --------------------------------------------------------------------------------------------


def machine_report() -> str:
    """One paragraph on the machine and the library versions."""
    try:
        usable: int | None = len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        usable = os.cpu_count()
    from importlib.metadata import PackageNotFoundError, version

    def _version(name: str) -> str:
        try:
            return version(name)
        except PackageNotFoundError:
            return "?"

    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    versions = (
        f"mujoco {mujoco.__version__}, numpy {np.__version__}, "
        f"ompl {_version('ompl')}, ruckig {_version('ruckig')}, mink {_version('mink')}"
    )
    return "\n".join(
        [
            f"machine: {cpu}; {os.cpu_count()} CPUs ({usable} usable); {platform.platform()}",
            f"python {platform.python_version()}; {versions}",
            f"load average at start: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} "
            "(other processes share these cores: compare relative numbers)",
        ]
    )


# --------------------------------------------------------------------------------------------
# Part 1: raw step rate
# --------------------------------------------------------------------------------------------


@dataclass
class ControlRecording:
    """The state after a trial's first controlled step and every control applied afterwards.

    Used as a per-step callback of :func:`reorient.rollout.episode.run_scene`; replaying ``ctrl`` from the
    recorded state repeats the trial's physics (arm moving, objects grasped and pushed) without
    any planning or Python control.
    """

    qpos: np.ndarray | None = None
    qvel: np.ndarray | None = None
    act: np.ndarray | None = None
    warmstart: np.ndarray | None = None
    time: float = 0.0
    ctrl: list[np.ndarray] = field(default_factory=list)
    ncon: list[int] = field(default_factory=list)

    def __call__(self, d: mujoco.MjData) -> None:
        if self.qpos is None:
            self.qpos, self.qvel, self.act = d.qpos.copy(), d.qvel.copy(), d.act.copy()
            self.warmstart, self.time = d.qacc_warmstart.copy(), float(d.time)
        else:
            self.ctrl.append(d.ctrl.copy())
        self.ncon.append(int(d.ncon))

    def initial_data(self, m: mujoco.MjModel) -> mujoco.MjData:
        """A fresh ``MjData`` at the recorded state."""
        d = mujoco.MjData(m)
        d.qpos[:], d.qvel[:], d.act[:] = self.qpos, self.qvel, self.act
        d.qacc_warmstart[:], d.time = self.warmstart, self.time
        return d


def _rate_row(model: str, what: str, steps: int, seconds: float, ncon: float) -> str:
    return (
        f"{model:5} {what:38} {steps:7d} {steps / seconds:10.0f} {1e6 * seconds / steps:8.1f}"
        f" {ncon:6.1f}"
    )


def step_rates(
    placed: Sequence[PlacedObject],
    modes: Sequence[str],
    rest_steps: int,
    repeats: int = 3,
    seed: int = 0,
) -> list[str]:
    """Steps/s of ``mj_step`` alone for each grasp model: at rest, and replaying a trial.

    Args:
        placed: The scene's objects.
        modes: Grasp models (``rigid`` builds the stock hand, ``slip`` the pad-hinge variant).
        rest_steps: Steps per timing at rest.
        repeats: Timings per reading; the fastest is reported (the others were disturbed).
        seed: Planner seed of the recorded trial.

    Returns:
        The printed lines.
    """
    step = mujoco.mj_step
    lines = [
        f"{'model':5} {'condition':38} {'steps':>7} {'steps/s':>10} {'us/step':>8} {'ncon':>6}"
    ]
    ik = PandaIK()
    for mode in modes:
        scene = build_scene([p.spec for p in placed], [p.X_WO for p in placed], slip=mode == "slip")
        m = scene.model
        d = scene.make_data()
        settle(scene, d)
        rest = mujoco.MjData(m)
        state = np.empty(mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_INTEGRATION))
        mujoco.mj_getState(m, d, state, mujoco.mjtState.mjSTATE_INTEGRATION)
        best_loop = best_n = np.inf
        for _ in range(repeats):
            mujoco.mj_setState(m, rest, state, mujoco.mjtState.mjSTATE_INTEGRATION)
            t0 = time.perf_counter()
            for _ in range(rest_steps):
                step(m, rest)
            best_loop = min(best_loop, time.perf_counter() - t0)
            mujoco.mj_setState(m, rest, state, mujoco.mjtState.mjSTATE_INTEGRATION)
            t0 = time.perf_counter()
            step(m, rest, rest_steps)
            best_n = min(best_n, time.perf_counter() - t0)
        ncon = float(rest.ncon)
        lines.append(
            _rate_row(mode, "at rest, python loop of mj_step", rest_steps, best_loop, ncon)
        )
        lines.append(
            _rate_row(mode, f"at rest, mj_step(nstep={rest_steps})", rest_steps, best_n, ncon)
        )

        rec = ControlRecording()
        result = run_scene(placed, mode=mode, ik=ik, seed=seed, callbacks=[rec])
        m = result.scene.model
        ctrls = np.array(rec.ctrl)
        n = len(ctrls)
        ncon_moving = float(np.mean(rec.ncon))
        best_loop = best_roll = np.inf
        from mujoco import rollout

        for _ in range(repeats):
            d = rec.initial_data(m)
            t0 = time.perf_counter()
            for c in ctrls:
                d.ctrl[:] = c
                step(m, d)
            best_loop = min(best_loop, time.perf_counter() - t0)
            d0 = rec.initial_data(m)
            s0 = np.empty(mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS))
            mujoco.mj_getState(m, d0, s0, mujoco.mjtState.mjSTATE_FULLPHYSICS)
            t0 = time.perf_counter()
            rollout.rollout(m, d0, s0[None], ctrls[None])
            best_roll = min(best_roll, time.perf_counter() - t0)
        lines.append(
            _rate_row(mode, "replayed trial, python loop (+ctrl copy)", n, best_loop, ncon_moving)
        )
        lines.append(
            _rate_row(mode, "replayed trial, mujoco.rollout (C loop)", n, best_roll, ncon_moving)
        )
    return lines


def controller_overhead(
    placed: Sequence[PlacedObject], modes: Sequence[str], steps: int = 1000, repeats: int = 5
) -> list[str]:
    """Per-step cost of :class:`reorient.rollout.controller.Controller` over a bare ``mj_step`` loop.

    Each reading runs the same physics twice from the same state: once through the controller
    (``follow`` of a smooth 7-joint motion, ``hold``), once as a plain loop that writes the same
    commands into ``data.ctrl`` and calls ``mj_step``; the difference per step is the
    controller's Python overhead (trace sampling every 10 steps included). Fastest of
    ``repeats``.

    Returns:
        The printed lines.
    """
    from reorient.planning.motion import JointTrajectory
    from reorient.rollout.controller import Controller

    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    lines = [
        f"{'model':5} {'phase':28} {'steps':>6} {'controller us/step':>19} "
        f"{'bare loop us/step':>18} {'overhead us/step':>17}"
    ]
    for mode in modes:
        scene = build_scene([p.spec for p in placed], [p.X_WO for p in placed], slip=mode == "slip")
        m, d = scene.model, scene.make_data()
        settle(scene, d)
        state = np.empty(mujoco.mj_stateSize(m, spec))
        mujoco.mj_getState(m, d, state, spec)
        probe = Controller(scene, d)
        dt, q0, g = probe.dt, scene.arm_q(d), probe.gripper_ctrl
        t = dt * np.arange(steps)
        w = 2 * np.pi / t[-1]
        amp = np.linspace(0.05, 0.15, 7)
        traj = JointTrajectory(
            t, q0 + amp * (1 - np.cos(w * t))[:, None], amp * (w * np.sin(w * t))[:, None]
        )
        arm = scene.arm_actuator_ids
        commands = {
            "follow (arm moving)": traj.q + probe.feedforward * traj.qd,
            "hold": np.repeat(q0[None], steps, axis=0),
        }
        for phase, cmd in commands.items():
            best_ctrl = best_bare = np.inf
            for _ in range(repeats):
                mujoco.mj_setState(m, d, state, spec)
                ctrl = Controller(scene, d)
                t0 = time.perf_counter()
                if phase == "hold":
                    ctrl.hold(steps * dt)
                else:
                    ctrl.follow(traj)
                best_ctrl = min(best_ctrl, time.perf_counter() - t0)
                mujoco.mj_setState(m, d, state, spec)
                t0 = time.perf_counter()
                for k in range(steps):
                    d.ctrl[arm] = cmd[k]
                    d.ctrl[scene.gripper_actuator_id] = g
                    mujoco.mj_step(m, d)
                best_bare = min(best_bare, time.perf_counter() - t0)
            lines.append(
                f"{mode:5} {phase:28} {steps:6d} {1e6 * best_ctrl / steps:19.2f} "
                f"{1e6 * best_bare / steps:18.2f} {1e6 * (best_ctrl - best_bare) / steps:17.2f}"
            )
    return lines


# --------------------------------------------------------------------------------------------
# Part 2: where a trial's wall time goes
# --------------------------------------------------------------------------------------------

Category = str | Callable[[str], str]


class Profiler:
    """Exclusive wall-time attribution to categories, by wrapping functions where they are
    looked up.

    The profiler keeps a current category; a wrapped call switches to its own category and back
    on return, and each interval of wall time is charged to the category current during it. The
    time of code that no wrapper covers goes to the enclosing wrapped call, or to ``other``.
    """

    def __init__(self) -> None:
        self.seconds: dict[str, float] = defaultdict(float)
        self.calls = 0
        self.steps = 0
        self._current = OTHER
        self._stack: list[str] = []
        self._last = time.perf_counter()
        self._patches: list[tuple[Any, str, Any]] = []

    def reset(self) -> None:
        """Zero the counters and start charging ``other`` from now."""
        self.seconds = defaultdict(float)
        self.calls = self.steps = 0
        self._current, self._stack, self._last = OTHER, [], time.perf_counter()

    def _enter(self, category: Category) -> None:
        now = time.perf_counter()
        parent = self._current
        self.seconds[parent] += now - self._last
        self._stack.append(parent)
        if parent not in ABSORBING:
            self._current = category(parent) if callable(category) else category
        self._last = now
        self.calls += 1

    def _exit(self) -> None:
        now = time.perf_counter()
        self.seconds[self._current] += now - self._last
        self._current = self._stack.pop()
        self._last = now

    def wrap(self, owner: Any, name: str, category: Category) -> None:
        """Replace ``owner.name`` (a module function or a class's method) by a timed wrapper."""
        original = getattr(owner, name, None)
        if original is None:
            return  # renamed or removed: nothing to time
        prof = self

        @functools.wraps(original)
        def timed(*args: Any, **kwargs: Any) -> Any:
            prof._enter(category)
            try:
                return original(*args, **kwargs)
            finally:
                prof._exit()

        self._patches.append((owner, name, original))
        setattr(owner, name, timed)

    def wrap_mj_step(self) -> None:
        """Time ``mujoco.mj_step`` (for every module that calls it as ``mujoco.mj_step``) and count
        steps, ``nstep`` included."""
        original = mujoco.mj_step
        prof = self

        def mj_step(m: Any, d: Any, nstep: int = 1) -> None:
            prof._enter("sim: mj_step")
            try:
                original(m, d, nstep)
            finally:
                prof._exit()
                prof.steps += nstep

        self._patches.append((mujoco, "mj_step", original))
        mujoco.mj_step = mj_step

    def restore(self) -> None:
        """Undo every wrap, newest first."""
        for owner, name, original in reversed(self._patches):
            setattr(owner, name, original)
        self._patches.clear()

    def overhead_per_call(self, n: int = 200_000) -> float:
        """Wall time one wrapper adds to a call [s] (measured on a no-op)."""

        class Box:
            @staticmethod
            def noop() -> None:
                return None

        bare = Box.noop
        t0 = time.perf_counter()
        for _ in range(n):
            bare()
        t_bare = time.perf_counter() - t0
        probe = Profiler()
        probe.wrap(Box, "noop", "probe")
        wrapped = Box.noop
        t0 = time.perf_counter()
        for _ in range(n):
            wrapped()
        t_wrapped = time.perf_counter() - t0
        probe.restore()
        return max(0.0, (t_wrapped - t_bare) / n)


def _collision(parent: str) -> str:
    # A collision query takes its parent's name: RRTConnect search or simplify, the start and
    # goal checks, or the pivot's own checks (already named so).
    return parent if parent.endswith("collision checks") else f"{parent} collision checks"


def instrument(prof: Profiler) -> None:
    """Install the timing wrappers of part 2 (see the module docstring)."""
    tr, pv, pl = reorient.rollout.episode, reorient.planning.pivot, reorient.planning.motion
    for name in (
        "object_box", "choose_pivot_edge", "candidate_edges", "grasp_candidates", "seeds_toward",
        "rigid_tcp_path", "slip_tcp_path", "object_path", "straight_line",
    ):  # fmt: skip
        prof.wrap(pv, name, "plan: edges / screw / grasp")
    prof.wrap(tr, "plan_pivot", "plan: pivot (rest)")
    prof.wrap(pv, "_check_free", "plan: pivot collision checks")
    for name in ("solve", "solve_with_seeds", "solve_path", "manipulability", "fk"):
        prof.wrap(PandaIK, name, "plan: IK")
    prof.wrap(tr, "plan_rrtconnect", "plan: RRTConnect ends + direct line")
    prof.wrap(pl.CollisionChecker, "_collide", _collision)
    prof.wrap(pl.CollisionChecker, "__init__", "plan: collision checker copy")

    # OMPL's classes are compiled: time SimpleSetup.solve (the tree search) and the simplifier
    # through a subclass, handed to reorient.planning.motion by a stand-in for its ``og`` module.
    og: Any = pl.og

    class TimedSetup(og.SimpleSetup):
        pass

    prof.wrap(TimedSetup, "solve", "plan: RRTConnect search")
    prof.wrap(TimedSetup, "simplifySolution", "plan: RRTConnect simplify")  # simplifyMax
    prof.wrap(pl, "_shortcut", "plan: RRTConnect simplify")  # the explicit shortcut steps
    og_proxy: Any = type(sys)("ompl_geometric_timed")
    og_proxy.__dict__.update({k: getattr(og, k) for k in dir(og) if not k.startswith("__")})
    og_proxy.SimpleSetup = TimedSetup
    prof._patches.append((pl, "og", og))
    pl.og = og_proxy

    for mod in (tr, pv):
        prof.wrap(mod, "dense_trajectory", "plan: timing (ruckig, splines)")
    prof.wrap(tr, "time_parameterize", "plan: timing (ruckig, splines)")
    prof.wrap_mj_step()
    for name in ("step", "follow", "hold", "gripper", "finger_opening"):
        prof.wrap(reorient.rollout.controller.Controller, name, "controller overhead")
    prof.wrap(reorient.rollout.controller.Controller, "_sample", "controller: pose sampling")
    rec = reorient.rollout.recording.RolloutRecorder
    for name in [n for n in vars(rec) if not n.startswith("__") and callable(vars(rec)[n])]:
        prof.wrap(rec, name, "logging (Rerun)")
    prof.wrap(rec, "__init__", "logging (Rerun)")
    for name in ("_log_plan_inputs", "_log_plan_result"):
        prof.wrap(tr, name, "logging (Rerun)")
    prof.wrap(tr, "build_scene", "scene build")
    prof.wrap(tr, "settle", "settle (python)")
    prof.wrap(reorient.rollout.judge, "judge", "metrics / checks")
    prof.wrap(tr, "_check_pivot", "metrics / checks")


@dataclass
class SceneTiming:
    """One profiled scene rollout, and the wall time of the same rollout without the profiler."""

    mode: str
    wall_s: float
    unprofiled_wall_s: float
    sim_s: float
    steps: int
    seconds: dict[str, float]
    calls: int
    trials: int


def profile_scenes(
    modes: Sequence[str],
    objects: Sequence[str],
    scenes: int,
    seed: int,
    rrd_dir: Path | None,
) -> tuple[dict[str, list[SceneTiming]], float]:
    """Run ``scenes`` scenes per mode (drawn as the evaluation draws them) under the profiler.

    Each scene is first run once without the profiler, for its plain wall time. With
    ``rrd_dir``, scene 0 of the first mode is run once more writing a Rerun recording there,
    reported as the mode ``<mode>+rrd``.

    Returns:
        Per mode the scene timings, and the profiler's estimated overhead per wrapped call [s].
    """
    ik = PandaIK()
    prof = Profiler()
    per_call = prof.overhead_per_call()
    runs: list[tuple[str, int, Path | None]] = [(m, i, None) for m in modes for i in range(scenes)]
    if rrd_dir is not None:
        runs.append((f"{modes[0]}+rrd", 0, rrd_dir / "bench.rrd"))
    out: dict[str, list[SceneTiming]] = defaultdict(list)
    for label, i, rrd in runs:
        placed = sample_scene(objects, scene_rng(seed, i))
        kwargs: dict[str, Any] = {
            "mode": label.split("+")[0],
            "ik": ik,
            "seed": seed * 100_003 + i,
            "rrd_path": rrd,
        }
        t0 = time.perf_counter()
        run_scene(placed, **kwargs)
        plain = time.perf_counter() - t0
        instrument(prof)
        try:
            prof.reset()
            t0 = time.perf_counter()
            res = run_scene(placed, **kwargs)
            wall = time.perf_counter() - t0
            prof.seconds[prof._current] += time.perf_counter() - prof._last
        finally:
            prof.restore()
        timing = SceneTiming(
            label, wall, plain, res.sim_s, prof.steps, dict(prof.seconds), prof.calls,
            len(res.objects),
        )  # fmt: skip
        out[label].append(timing)
    return out, per_call


def breakdown_table(runs: dict[str, list[SceneTiming]], per_call: float) -> list[str]:
    """The wall-time table of part 2: seconds per scene and percent, one column pair per mode."""
    labels = list(runs)
    cats = list(ROWS) + sorted({c for r in runs.values() for s in r for c in s.seconds} - set(ROWS))
    mean = {
        lab: {c: float(np.mean([s.seconds.get(c, 0.0) for s in runs[lab]])) for c in cats}
        for lab in labels
    }
    walls = {lab: float(np.mean([s.wall_s for s in runs[lab]])) for lab in labels}
    width = max(len(c) for c in [*cats, "wall of the same scenes, not profiled"])
    head = f"{'category':{width}}" + "".join(f" {lab + ' s/scene':>17} {'%':>6}" for lab in labels)
    lines = [head, "-" * len(head)]

    def row(name: str, values: dict[str, float]) -> str:
        return f"{name:{width}}" + "".join(
            f" {values[lab]:17.3f} {100 * values[lab] / walls[lab]:5.1f}%" for lab in labels
        )

    groups = {
        "planning (all plan: rows)": lambda c: c.startswith("plan:"),
        "simulation (mj_step)": lambda c: c == "sim: mj_step",
        "controller + sampling": lambda c: c.startswith("controller"),
    }
    for c in cats:
        if any(mean[lab][c] > 0 for lab in labels):
            lines.append(row(c, {lab: mean[lab][c] for lab in labels}))
    lines.append("-" * len(head))
    for name, pick in groups.items():
        total = {lab: sum(v for c, v in mean[lab].items() if pick(c)) for lab in labels}
        lines.append(row(name, total))
    lines.append(row("total wall (sum of rows)", {lab: sum(mean[lab].values()) for lab in labels}))
    lines.append(row("total wall (measured)", walls))
    plain = {lab: float(np.mean([s.unprofiled_wall_s for s in runs[lab]])) for lab in labels}
    lines.append(row("wall of the same scenes, not profiled", plain))
    lines.append("")
    for lab in labels:
        r = runs[lab]
        steps = float(np.mean([s.steps for s in r]))
        sim = mean[lab]["sim: mj_step"]
        ctl = mean[lab]["controller overhead"] + mean[lab]["controller: pose sampling"]
        calls = float(np.mean([s.calls for s in r]))
        lines.append(
            f"{lab}: {len(r)} scene(s), {steps:.0f} steps/scene; mj_step {1e6 * sim / steps:.1f} "
            f"us/step, controller + sampling {1e6 * ctl / steps:.1f} us/step; "
            f"{calls:.0f} wrapped calls/scene, profiler overhead about "
            f"{calls * per_call:.3f} s/scene ({1e6 * per_call:.2f} us/call, inside the rows above)"
        )
    return lines


def ratio_lines(runs: dict[str, list[SceneTiming]]) -> list[str]:
    """Part 3: wall time over pure physics time, two readings, per mode.

    The wall time is the unprofiled run's; the physics time is the wall time spent inside
    ``mj_step`` in the profiled run of the same scene (same steps, same contacts).
    """
    lines = [
        f"{'mode':10} {'wall s/scene':>12} {'mj_step s':>10} {'sim s':>8} {'steps':>6} "
        f"{'wall/mj_step':>13} {'wall/sim time':>14}"
    ]
    for lab, r in runs.items():
        wall = sum(s.unprofiled_wall_s for s in r)
        phys = sum(s.seconds.get("sim: mj_step", 0.0) for s in r)
        sim = sum(s.sim_s for s in r)
        steps = sum(s.steps for s in r)
        n = len(r)
        lines.append(
            f"{lab:10} {wall / n:12.3f} {phys / n:10.3f} {sim / n:8.2f} {steps / n:6.0f} "
            f"{wall / phys:13.2f} {wall / sim:14.4f}"
        )
    lines.append(
        "(per scene: all of run_scene, i.e. scene build, settle, each object's planning and "
        "execution, the return home and the final 1 s hold; wall without the profiler)"
    )
    return lines


# --------------------------------------------------------------------------------------------
# Part 4: evaluation throughput
# --------------------------------------------------------------------------------------------


def throughput_lines(
    modes: Sequence[str], objects: Sequence[str], scenes: int, seed: int, workers: Sequence[int]
) -> list[str]:
    """Trials per minute of :func:`reorient.evaluation.runner.evaluate` for each worker count.

    Each run starts from an empty temporary folder, so it includes process start-up (imports and
    the IK model compile in each worker) and the pool's tail, as a real evaluation does once.
    """
    lines = [
        f"{'workers':>7} {'scenes':>6} {'trials':>6} {'wall s':>8} {'trials/min':>11} "
        f"{'scene s (mean)':>15} {'900 trials in':>14}"
    ]
    for k in workers:
        with tempfile.TemporaryDirectory(prefix="reorient_bench_") as tmp:
            t0 = time.perf_counter()
            summary = evaluate(modes, objects, scenes, seed, tmp, workers=k, progress=False)
            wall = time.perf_counter() - t0
            rows = reorient.evaluation.runner.read_rows(Path(tmp) / "trials.jsonl")
        trials = len(rows)
        per_scene = {(r["mode"], r["scene"]): r["scene_wall_s"] for r in rows}
        rate = 60.0 * trials / wall
        lines.append(
            f"{k:7d} {summary['scenes']:6d} {trials:6d} {wall:8.1f} {rate:11.1f} "
            f"{np.mean(list(per_scene.values())):15.2f} {900 / rate:11.1f} min"
        )
    return lines


# --------------------------------------------------------------------------------------------


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """The command line (see ``--help``)."""
    p = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--scenes", type=int, default=8, help="profiled scenes per mode (part 2)")
    p.add_argument("--seed", type=int, default=0, help="run seed; scene i is drawn from (seed, i)")
    p.add_argument("--mode", choices=(*PIVOT_MODES, "both"), default="both", help="grasp model")
    p.add_argument(
        "--objects", default=",".join(OBJECT_KINDS), help="object kinds, one of each per scene"
    )
    p.add_argument("--rest-steps", type=int, default=5000, help="steps per at-rest timing (part 1)")
    p.add_argument("--eval-scenes", type=int, default=12, help="scenes per mode per worker count")
    p.add_argument(
        "--workers", default="1,2", help="comma-separated worker counts for the throughput part"
    )
    p.add_argument("--no-rrd", action="store_true", help="skip the scene with a Rerun recording")
    p.add_argument(
        "--sections", default=",".join(SECTIONS), help=f"comma-separated subset of {SECTIONS}"
    )
    args = p.parse_args(argv)
    args.modes = list(PIVOT_MODES) if args.mode == "both" else [args.mode]
    args.objects = [k.strip() for k in args.objects.split(",") if k.strip()]
    bad = [k for k in args.objects if k not in OBJECT_KINDS]
    if bad:
        p.error(f"unknown object kind(s) {bad}; valid: {OBJECT_KINDS}")
    args.sections = [s.strip() for s in args.sections.split(",") if s.strip()]
    bad = [s for s in args.sections if s not in SECTIONS]
    if bad:
        p.error(f"unknown section(s) {bad}; valid: {SECTIONS}")
    args.workers = [int(w) for w in args.workers.split(",") if w.strip()]
    if args.scenes < 1 or args.eval_scenes < 1 or not args.workers or min(args.workers) < 1:
        p.error("--scenes, --eval-scenes and each worker count must be at least 1")
    return args


def main(argv: Sequence[str] | None = None) -> int:
    """Run the selected parts and print their tables."""
    args = parse_args(argv)
    t_start = time.perf_counter()
    print(machine_report())
    print(
        f"reorient at {Path(reorient.__file__).parent}; modes {args.modes}; objects "
        f"{args.objects}; seed {args.seed}"
    )
    if "steps" in args.sections:
        print("\n== 1. Raw MuJoCo step rate (scene 0: three objects, Panda, table; dt 2 ms) ==")
        placed = sample_scene(args.objects, scene_rng(args.seed, 0))
        for line in step_rates(placed, args.modes, args.rest_steps, seed=args.seed * 100_003):
            print(line)
        print("(fastest of 3; ncon: mean number of contacts)")
        print("\nController overhead over a bare mj_step loop (same physics, same commands):")
        for line in controller_overhead(placed, args.modes):
            print(line)
    if "trial" in args.sections:
        print(f"\n== 2. Where a scene's wall time goes ({args.scenes} scene(s) per mode) ==")
        with tempfile.TemporaryDirectory(prefix="reorient_bench_rrd_") as tmp:
            runs, per_call = profile_scenes(
                args.modes, args.objects, args.scenes, args.seed,
                None if args.no_rrd else Path(tmp),
            )  # fmt: skip
        for line in breakdown_table(runs, per_call):
            print(line)
        print("\n== 3. Wall time over pure physics time ==")
        for line in ratio_lines(runs):
            print(line)
    if "eval" in args.sections:
        print(
            f"\n== 4. Evaluation throughput ({args.eval_scenes} scene(s) per mode, "
            f"{len(args.objects)} trials per scene) =="
        )
        for line in throughput_lines(
            args.modes, args.objects, args.eval_scenes, args.seed, args.workers
        ):
            print(line)
        print("(wall includes worker start-up: imports and the IK model compile per process)")
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    print(
        f"\nbenchmark wall time {time.perf_counter() - t_start:.0f} s; load average at end "
        f"{load[0]:.2f} {load[1]:.2f} {load[2]:.2f}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
