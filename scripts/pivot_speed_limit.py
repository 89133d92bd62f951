"""Measure how fast a pivot can turn before objects slip or slide: success per grasp model,
object kind and mean pivot speed.

For each speed, each grasp model runs the same random scenes (three objects each, the standard
sampler, scene ``i`` from ``(seed, i)``) with ``reorient.planning.pivot.PIVOT_SPEEDS[mode]`` set
to that speed in the worker processes (nothing else changes), and the script prints, per model,
speed and kind, the successes, the failure labels and the median robot time per object
(``cycle_s``) and final position error against the planned goal (``pos mm``, all trials). The
speeds the package uses (``PIVOT_SPEEDS``) are the fastest at which no kind
loses successes against the slowest speed measured, less a margin (see docs/history.md, Pivot
speed).

Usage::

    .venv/bin/python scripts/pivot_speed_limit.py --speeds 0.6,1.2,1.8,2.4 --scenes 30 --seed 11
"""

from __future__ import annotations

import argparse
import time
from collections import Counter, defaultdict
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from reorient.config import select_offscreen_gl

select_offscreen_gl()

from reorient.geometry.objects import OBJECT_KINDS  # noqa: E402
from reorient.planning import pivot  # noqa: E402
from reorient.planning.pivot import PIVOT_MODES  # noqa: E402
from reorient.rollout.episode import run_scene  # noqa: E402
from reorient.sim.sampling import sample_scene, scene_rng  # noqa: E402


def parse_args() -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--speeds", default="0.6,1.2,1.8,2.4", help="mean pivot speeds [rad/s]")
    p.add_argument("--modes", default="rigid,slip", help=f"grasp models, of {PIVOT_MODES}")
    p.add_argument("--scenes", type=int, default=30, help="random scenes per speed and model")
    p.add_argument("--seed", type=int, default=11, help="scene seed")
    p.add_argument("--workers", type=int, default=2, help="processes")
    return p.parse_args()


Row = tuple[str, float, str, bool, str, float, float]


def run_one(task: tuple[str, float, int, int]) -> list[Row]:
    mode, speed, seed, index = task
    pivot.PIVOT_SPEEDS[mode] = speed  # this worker's override; the package is unchanged
    placed = sample_scene(list(OBJECT_KINDS), scene_rng(seed, index))
    result = run_scene(placed, mode=mode, seed=seed)
    rows = []
    for obj in result.objects:
        m = obj.metrics
        if m is None or m.failure == "already_upright":
            continue
        cycle = float("nan") if obj.cycle_s is None else obj.cycle_s
        rows.append(
            (mode, speed, obj.kind, bool(m.success), m.failure or "ok", cycle, m.position_error_m)
        )
    return rows


def main() -> None:
    args = parse_args()
    speeds = [float(v) for v in args.speeds.split(",")]
    modes = args.modes.split(",")
    tasks = [(m, v, args.seed, i) for m in modes for v in speeds for i in range(args.scenes)]
    wall0 = time.perf_counter()
    table: dict[tuple[str, float, str], list[tuple[bool, str, float, float]]] = defaultdict(list)
    with ProcessPoolExecutor(args.workers) as pool:
        for rows in pool.map(run_one, tasks):
            for mode, speed, kind, ok, label, cycle, pos in rows:
                table[mode, speed, kind].append((ok, label, cycle, pos))
    print(f"{args.scenes} scenes per speed and model, seed {args.seed}; "
          f"{time.perf_counter() - wall0:.0f} s wall")  # fmt: skip
    print(
        f"{'mode':5} {'rad/s':>5} {'kind':8} {'success':>9} {'cycle s':>7} {'pos mm':>6}  failures"
    )
    for mode in modes:
        for speed in speeds:
            for kind in OBJECT_KINDS:
                rows = table.get((mode, speed, kind), [])
                if not rows:
                    continue
                ok = sum(r[0] for r in rows)
                fails = Counter(r[1] for r in rows if not r[0])
                cycles = [r[2] for r in rows if np.isfinite(r[2])]
                cycle = f"{np.median(cycles):.2f}" if cycles else "-"
                why = ", ".join(f"{n} {k}" for k, n in sorted(fails.items()))
                pos = 1e3 * float(np.median([r[3] for r in rows]))
                n = f"{ok:4}/{len(rows):<4}"
                print(f"{mode:5} {speed:5.2f} {kind:8} {n} {cycle:>7} {pos:6.1f}  {why}")


if __name__ == "__main__":
    main()
