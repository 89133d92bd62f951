"""Open-loop replay of exported plans against the closed-loop rollout, object for object.

Each trial draws one object alone on the table (kinds in turn, ``scene_rng(seed, trial)``), runs
its closed-loop rollout (:func:`reorient.rollout.episode.run_scene`), then exports its plan
(:func:`reorient.rollout.export.export_plan`: 1 kHz joint commands and gripper actions) and
replays the file open-loop (:func:`reorient.rollout.export.replay_plan`: nothing planned again).
An object alone keeps the two comparable: the export plans from the settled scene, as the
rollout's first (here only) object is planned. The rollout's approach seed is the export's.

Prints per kind the rollout's and the replay's successes (Wilson 95% intervals), how many agree,
and each disagreement with both labels; ``--json FILE`` also writes one record per trial.

Usage::

    .venv/bin/python scripts/replay_study.py --trials 100 --seed 0 --mode slip --workers 2
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from reorient.evaluation.stats import rate_text
from reorient.geometry.objects import ALL_KINDS, OBJECT_KINDS
from reorient.planning.pivot import PIVOT_MODES, PlanningFailure
from reorient.rollout.episode import run_scene
from reorient.rollout.export import export_plan, load_plan, replay_plan, write_plan
from reorient.sim.sampling import sample_scene, scene_rng


def trial(args: tuple[str, str, int, int, str]) -> dict[str, Any]:
    """One trial: ``(kind, mode, seed, index, folder)`` -> its record."""
    kind, mode, seed, index, folder = args
    placed = sample_scene([kind], scene_rng(seed, index))
    rollout = run_scene(placed, mode=mode, seed=seed).objects[0]
    assert rollout.metrics is not None  # run_scene judges every object
    record: dict[str, Any] = {
        "trial": index, "kind": kind, "mode": mode,
        "rollout_success": rollout.metrics.success, "rollout_failure": rollout.metrics.failure,
    }  # fmt: skip
    try:
        plan = export_plan(placed, 0, mode, seed=seed * 100)  # the rollout's approach seed
    except PlanningFailure as err:
        return {**record, "replay_success": False, "replay_failure": err.reason,
                "limits_ok": None}  # fmt: skip
    path = Path(folder) / f"plan_{mode}_{index:04d}.json"
    write_plan(plan, path)  # replayed from the file, as a user would
    replayed = replay_plan(load_plan(path))
    path.unlink()
    ok = all(s["ok"] for s in plan["limits"]["segments"].values())
    return {**record, "replay_success": replayed.success, "replay_failure": replayed.failure,
            "limits_ok": ok}  # fmt: skip


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    p.add_argument("--trials", type=int, default=100, help="objects (default 100)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--mode", choices=PIVOT_MODES, default="slip")
    p.add_argument("--objects", default=",".join(OBJECT_KINDS),
                   help="kinds, one per trial in turn (default: the study's three)")  # fmt: skip
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--json", default=None, metavar="FILE", help="write the records here")
    p.add_argument("--tmp", default="runs/replay_study", help="where the plan files are written")
    args = p.parse_args(argv)
    kinds = [k.strip() for k in args.objects.split(",") if k.strip()]
    bad = [k for k in kinds if k not in ALL_KINDS]
    if bad or not kinds or args.trials < 1 or args.workers < 1:
        p.error(f"--objects: unknown {bad} (valid: {', '.join(ALL_KINDS)}); --trials and "
                "--workers at least 1")  # fmt: skip
    Path(args.tmp).mkdir(parents=True, exist_ok=True)
    jobs = [(kinds[i % len(kinds)], args.mode, args.seed, i, args.tmp) for i in range(args.trials)]
    t0 = time.perf_counter()
    if args.workers == 1:
        records = [trial(j) for j in jobs]
    else:
        with ProcessPoolExecutor(args.workers) as pool:
            records = list(pool.map(trial, jobs))
    wall = time.perf_counter() - t0
    print(f"{args.trials} objects alone, {args.mode}, seed {args.seed}: closed-loop rollout "
          f"against its exported plan replayed open-loop ({wall:.0f} s)")  # fmt: skip
    print("| kind | rollout | replay | agree | plans within limits |")
    print("|---|---|---|---|---|")
    for kind in [*kinds, "all"]:
        sel = [r for r in records if kind in ("all", r["kind"])]
        a = sum(r["rollout_success"] for r in sel)
        b = sum(r["replay_success"] for r in sel)
        same = sum(r["rollout_success"] == r["replay_success"] for r in sel)
        lim = [r["limits_ok"] for r in sel if r["limits_ok"] is not None]
        print(f"| {kind} | {rate_text(a, len(sel))} | {rate_text(b, len(sel))} | "
              f"{same}/{len(sel)} | {sum(lim)}/{len(lim)} |")  # fmt: skip
    for r in records:
        if r["rollout_success"] != r["replay_success"]:
            print(f"trial {r['trial']} {r['kind']}: rollout {r['rollout_failure'] or 'ok'}, "
                  f"replay {r['replay_failure'] or 'ok'}")  # fmt: skip
    if args.json:
        Path(args.json).write_text(json.dumps({"args": vars(args), "wall_s": wall,
                                               "trials": records}, indent=1) + "\n")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
