"""Check the planned motions of random scenes against the Panda's published limits.

For each object of each scene (drawn as ``evaluate`` draws them, from ``--seed``), the pivot is
planned from where the object lies after the scene settles (every object in turn, none moved),
and its approach from the home posture (RRTConnect, timed by ruckig), descent, pivot and
retreat, timed as a rollout times them, are sampled at the robot's
1 kHz command rate and validated (:func:`reorient.planning.limits.validate`: joint position,
velocity, acceleration, jerk, torque and torque rate (as if sent as torque commands) by MuJoCo's
inverse dynamics of the scene's arm, and the flange's Cartesian velocity, acceleration and
jerk). Each segment starts and ends at
rest. Prints, per segment, the worst ratio of each limit (1 is the limit) over every plan, how
many plans break one (the torque rate aside: it binds torque commands, and a plan is sent as
joint positions) and the segments' median durations::

    .venv/bin/python scripts/check_limits.py --trials 5 --seed 0 --mode slip

Planned motions only: the torques of the contacts of an executed pivot are not included.
"""

from __future__ import annotations

import argparse
from collections import defaultdict

import numpy as np

from reorient.geometry.objects import OBJECT_KINDS
from reorient.planning.ik import PandaIK
from reorient.planning.limits import COMMAND_DT, LIMIT_NAMES, resample, validate
from reorient.planning.motion import CollisionChecker, plan_rrtconnect, time_parameterize
from reorient.planning.pivot import PlanningFailure, dense_trajectory, plan_pivot
from reorient.rollout.controller import settle
from reorient.rollout.moves import RRT_TIMEOUT
from reorient.sim.panda import HOME_Q
from reorient.sim.sampling import sample_scene, scene_rng
from reorient.sim.scene import build_scene


def main() -> int:
    p = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    p.add_argument("--trials", type=int, default=5, help="random scenes")
    p.add_argument("--seed", type=int, default=0, help="seed of the scenes")
    p.add_argument("--mode", choices=("rigid", "slip"), default="slip", help="grasp model")
    args = p.parse_args()
    ik = PandaIK()
    worst: dict[str, dict[str, tuple[float, str]]] = defaultdict(dict)
    broken: dict[str, int] = defaultdict(int)
    durations: dict[str, list[float]] = defaultdict(list)
    plans = 0
    for index in range(args.trials):
        placed = sample_scene(list(OBJECT_KINDS), scene_rng(args.seed, index))
        scene = build_scene([o.spec for o in placed], [o.X_WO for o in placed],
                            slip=args.mode == "slip")  # fmt: skip
        data = scene.make_data()
        settle(scene, data)
        for i, obj in enumerate(placed):
            try:
                plan = plan_pivot(
                    obj.spec, scene.object_pose(data, i), i, ik, HOME_Q, scene.table_z,
                    mode=args.mode, checker=CollisionChecker(scene, data),
                )  # fmt: skip
            except (PlanningFailure, ValueError):
                continue
            plans += 1
            checker = CollisionChecker(scene, data)
            path = plan_rrtconnect(checker, HOME_Q, plan.q_pregrasp, RRT_TIMEOUT, seed=index)
            approach = {} if path is None else {"approach": time_parameterize(path, COMMAND_DT)}
            segments = {
                **approach,
                "descent": dense_trajectory(plan.descent, plan.descent_duration, COMMAND_DT),
                "pivot": plan.pivot_trajectory(COMMAND_DT),
                "retreat": dense_trajectory(plan.retreat, plan.retreat_duration, COMMAND_DT),
            }
            for name, traj in segments.items():
                q = resample(traj.t, traj.q, traj.qd)
                report = validate(q, scene.model, scene.arm_dof_adr, torque_commands=True)
                # A joint position stream: the torque rate is the robot's own controller's.
                broken[name] += any(r > 1.0 for k, r in report.ratios.items() if k != "torque rate")
                durations[name].append(traj.duration)
                for limit, ratio in report.ratios.items():
                    where = f"scene {index} object {i}, {report.where[limit]}"
                    if ratio > worst[name].get(limit, (-np.inf, ""))[0]:
                        worst[name][limit] = (ratio, where)
    print(f"{plans} {args.mode} plans of {args.trials} scenes (seed {args.seed}); worst ratio to "
          "each limit (1: at the limit)")  # fmt: skip
    print(f"{'limit':26} " + " ".join(f"{s:>8}" for s in worst))
    for limit in LIMIT_NAMES:
        print(f"{limit:26} " + " ".join(f"{worst[s][limit][0]:8.3f}" for s in worst))
    print(
        "plans breaking a limit (torque rate aside): "
        + ", ".join(f"{s} {broken[s]}" for s in worst)
    )
    print("median duration [s]: " + ", ".join(f"{s} {np.median(durations[s]):.2f}" for s in worst))
    for s in worst:
        name = max(worst[s], key=lambda k: worst[s][k][0])
        print(f"{s}: worst {name} {worst[s][name][0]:.3f} ({worst[s][name][1]})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
