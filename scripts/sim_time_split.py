"""Where a scene's *simulated* time goes: the arm's motions, and the holds and waits between them.

``scripts/benchmark.py`` splits a scene's wall time; at the physics floor (wall time equal to
``mj_step`` time) what is left is the simulated time itself, so the throughput a faster planner can
reach is bounded by how many simulated seconds a scene needs. This script runs scenes as
``evaluate`` does and sums the simulated seconds of every controller run by what asked for it:
the motion that is followed (``follow``: the pivots' descents, turns and retreats, the approaches
between them), the holds (``hold``: fixed waits after a pivot, after a close, at home before the
final judgement, and the waits for the objects to come to rest) and the gripper's ramps.

The controller is not changed: its run method is wrapped to count steps and the caller that asked
for them, read from the call stack (a diagnostic; nothing else reads it).

Usage::

    .venv/bin/python scripts/sim_time_split.py --mode slip --scenes 6
"""

from __future__ import annotations

import argparse
import traceback
from collections import Counter

from reorient.evaluation.runner import run_one_scene
from reorient.rollout import controller

#: The controller's own entry points; the frame that called one of them names the phase.
ENTRY_POINTS = ("follow", "hold", "gripper")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mode", choices=("rigid", "slip"), default="slip")
    ap.add_argument("--scenes", type=int, default=6, help="scenes 0..N-1 of the seed")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--objects", default="cuboid,cylinder,bottle")
    args = ap.parse_args()

    seconds: Counter[str] = Counter()
    run = controller.Controller._run

    def counted(self, q_ref, sample, *rest, **kw):  # type: ignore[no-untyped-def]
        names = [f.name for f in traceback.extract_stack(limit=8)[:-1]]
        entry = max((k for k, n in enumerate(names) if n in ENTRY_POINTS), default=None)
        if entry is None:
            phase = "other"
        else:
            caller = next((n for n in reversed(names[:entry]) if n not in ENTRY_POINTS), "?")
            phase = f"{names[entry]} from {caller}"
        seconds[phase] += len(sample) * self.dt
        return run(self, q_ref, sample, *rest, **kw)

    controller.Controller._run = counted
    kinds = args.objects.split(",")
    for i in range(args.scenes):
        run_one_scene(args.mode, kinds, args.seed, i, path_search="grid")
    total = sum(seconds.values())
    print(f"{args.mode}: {args.scenes} scenes of {args.objects}, seed {args.seed}")
    print(f"{'phase':36s} {'sim s/scene':>11s} {'%':>6s}")
    for phase, s in seconds.most_common():
        print(f"{phase:36s} {s / args.scenes:11.2f} {100 * s / total:6.1f}")
    print(f"{'all controlled steps':36s} {total / args.scenes:11.2f} {100.0:6.1f}")


if __name__ == "__main__":
    main()
