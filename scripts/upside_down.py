"""Upside-down objects alone on the table: how often each grasp model stands them up.

Each trial rests one object on its upside-down pose (the resting pose of its pivot graph whose up
axis points most nearly down) at a position drawn from the random scenes' region
(:func:`reorient.sim.sampling.sample_position`) and a random yaw, with nothing else on the table,
and runs the scene once per grasp model: the plan through the pivot graph, each pivot planned from
where the last left the object. A kind whose upside-down pose has no graspable plan is reported as
unreachable and not run. The random draws are those of ``scene_rng(seed, trial)``, the same for
every kind and mode.

Prints per kind and mode the successes with their 95% Wilson interval, the median pivots executed
and robot time, and the failures by label; ``--json FILE`` also writes them with one record per
trial.

Usage::

    .venv/bin/python scripts/upside_down.py --trials 30 --seed 0 \
        --json data/results/upside_down.json
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from reorient.evaluation.stats import rate_text
from reorient.geometry.mesh_object import ycb_object
from reorient.geometry.objects import MESH_KINDS, ObjectSpec, resting_pose_on_table
from reorient.rollout.episode import run_scene
from reorient.rollout.rows import trial_row
from reorient.sim.sampling import PlacedObject, sample_position, scene_rng
from reorient.sim.scene import TABLE_Z

#: The kinds tried by default: the mustard bottle and the bleach cleanser stand on their caps
#: (a roll over the shoulder first), the sugar box on its top, the soup can on its lid.
DEFAULT_KINDS = ("bottle", "bleach_cleanser", "sugar_box", "tomato_soup_can")
#: What each trial's record keeps of its row.
RECORD_KEYS = ("success", "failure", "pivots", "tilt_deg", "cycle_s", "detail")


def upside_down_pose(kind: str) -> int:
    """Index of the resting pose of ``kind`` whose up axis points most nearly down."""
    graph = ycb_object(kind).graph
    up = ycb_object(kind).up_axes_O[0]
    return max(graph.poses, key=lambda p: float(p.normal_O @ up)).index


def run(kind: str, mode: str, trials: int, seed: int) -> dict:
    """The trials of one kind and grasp model: its upside-down pose, its plan's length (None:
    unreachable, nothing run) and one record per trial."""
    graph, index = ycb_object(kind).graph, upside_down_pose(kind)
    pose, plan = graph.poses[index], graph.plan(index)
    entry = {
        "kind": kind,
        "mode": mode,
        "pose_index": index,
        "pose_probability": pose.probability,
        "planned_pivots": None if plan is None else len(plan),
        "rows": [],
    }
    if plan is None:
        return entry
    spec = ObjectSpec.bottle() if kind == "bottle" else ObjectSpec.scan(kind)
    for trial in range(trials):
        rng = scene_rng(seed, trial)
        xy, yaw = sample_position(rng), rng.uniform(0.0, 2.0 * np.pi)
        R = Rotation.from_euler("z", yaw).as_matrix() @ pose.R_WO
        X = resting_pose_on_table(spec, R, xy, TABLE_Z)
        res = run_scene([PlacedObject(spec, X)], mode=mode, seed=trial)
        row = trial_row(res.objects[0], trial, seed, res.wall_s)
        entry["rows"].append({key: row[key] for key in RECORD_KEYS})
    return entry


def table_line(entry: dict) -> str:
    """One line of the printed table."""
    rows = entry["rows"]
    cells = [entry["kind"], f"{entry['pose_index']} ({entry['pose_probability']:.3f})",
             str(entry["planned_pivots"] or "-"), entry["mode"]]  # fmt: skip
    if not rows:
        return "| " + " | ".join([*cells, "unreachable", "-", "-", "-"]) + " |"
    cycles = [r["cycle_s"] for r in rows if r["success"] and r["cycle_s"]]
    fails = Counter(r["failure"] for r in rows if not r["success"])
    cells += [
        rate_text(sum(r["success"] for r in rows), len(rows)),
        f"{np.median([r['pivots'] for r in rows]):.0f}",
        f"{np.median(cycles):.1f}" if cycles else "-",
        ", ".join(f"{f} {c}" for f, c in sorted(fails.items())) or "-",
    ]
    return "| " + " | ".join(cells) + " |"


def main() -> int:
    p = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    p.add_argument(
        "--kinds",
        default=",".join(DEFAULT_KINDS),
        help=f"comma-separated scanned kinds (valid: {', '.join(MESH_KINDS)})",
    )
    p.add_argument("--modes", default="slip,rigid", help="comma-separated: slip, rigid")
    p.add_argument("--trials", type=int, default=30, help="trials per kind and mode")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", type=Path, default=None, help="also write the results here")
    args = p.parse_args()  # fmt: skip
    kinds = [k for k in args.kinds.split(",") if k]
    unknown = [k for k in kinds if k not in MESH_KINDS]
    if unknown:
        p.error(f"unknown kinds {unknown}; valid: {', '.join(MESH_KINDS)}")
    modes = [m for m in args.modes.split(",") if m]
    if not modes or any(m not in ("slip", "rigid") for m in modes):
        p.error(f"--modes {args.modes!r}: valid modes are slip and rigid")
    if args.trials < 1:
        p.error("--trials must be at least 1")
    t0 = time.perf_counter()
    print("| object | pose (p) | planned | mode | success | pivots | cycle s | failures |")
    print("|---|---|---|---|---|---|---|---|")
    results = []
    for kind in kinds:
        for mode in modes:
            results.append(run(kind, mode, args.trials, args.seed))
            print(table_line(results[-1]), flush=True)
    wall = time.perf_counter() - t0
    print(f"wall {wall:.0f} s", file=sys.stderr)
    if args.json is not None:
        out = {"seed": args.seed, "trials": args.trials, "wall_s": wall, "results": results}
        args.json.write_text(json.dumps(out, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
