"""Benchmark simulation and planning: step rate, where a scene's time goes, throughput.

Prints, in one run:

1. the raw MuJoCo step rate of a three-object scene at rest (``mujoco.mj_step`` in a Python loop
   and as one ``mj_step(..., nstep)`` call), rigid and slip models;
2. where a scene's wall time goes, from the spans every rollout records itself
   (:attr:`reorient.rollout.episode.SceneResult.timings`: scene build, settle, pivot planning,
   approach planning, ``mj_step``, per-step callbacks, recording, judging, the rest), in seconds
   per scene and percent, with and without a Rerun recording;
3. the ratio of a scene's wall time to its physics time (the wall time inside ``mj_step``) and to
   its simulated time;
4. evaluation throughput (trials per minute, a trial being one object) for 1 and 2 workers, from
   :func:`reorient.evaluation.runner.evaluate` into a temporary folder, and the same with the Ray
   backend (``--ray-workers``, a local Ray instance; skipped when Ray is not installed).

With ``--json FILE`` the headline numbers of the same run are also written as JSON:
``{"wall_over_mj_step": {"rigid": x, "slip": y}, "trials_per_min": {"1": a, "2": b},
"cycle_s_median": {"rigid": c, "slip": d}}`` (parts 3, 4 and 2: the median robot time per
object over the part-2 scenes), ``"trials_per_min_ray": {"2": e}`` with the Ray backend, and
``"plan_pivot_s_per_object"`` (part 2: pivot planning wall time per object). With
``--json-key KEY`` they go under that key of the file, its other keys kept
(``data/results/benchmark.json`` holds ``before``, measured on main before the batched
planning, and ``after``, rewritten by ``make studies``).

Nothing is patched: the package measures its own spans. For a finer split of one span, profile
it, e.g. ``python -m cProfile -s cumtime -m reorient demo --rrd runs/p.rrd | head -40``.

Usage::

    .venv/bin/python scripts/benchmark.py                     # defaults: about 1-2 minutes
    .venv/bin/python scripts/benchmark.py --scenes 6 --mode slip --seed 1
    .venv/bin/python scripts/benchmark.py --sections steps,scene   # skip the evaluation part
    .venv/bin/python scripts/benchmark.py --json runs/benchmark.json
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import tempfile
import time
from collections.abc import Sequence
from importlib.metadata import PackageNotFoundError, version
from importlib.util import find_spec
from pathlib import Path

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # as the tests and the evaluation workers run

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from reorient.evaluation.manifest import cpu_model, usable_cores  # noqa: E402
from reorient.evaluation.runner import evaluate, read_rows  # noqa: E402
from reorient.geometry.objects import OBJECT_KINDS  # noqa: E402
from reorient.planning.ik import DEFAULT_PATH_SEARCH, PATH_SEARCHES, PandaIK  # noqa: E402
from reorient.planning.pivot import PIVOT_MODES  # noqa: E402
from reorient.rollout.controller import settle  # noqa: E402
from reorient.rollout.episode import run_scene  # noqa: E402
from reorient.rollout.results import TIMING_SPANS, SceneResult  # noqa: E402
from reorient.sim.sampling import PlacedObject, sample_scene, scene_rng  # noqa: E402
from reorient.sim.scene import build_scene  # noqa: E402

SECTIONS = ("steps", "scene", "eval")


def _version(name: str) -> str:
    try:
        return version(name)
    except PackageNotFoundError:
        return "?"


def machine_report() -> str:
    """One paragraph on the machine and the library versions."""
    cpu, usable = cpu_model(), usable_cores()
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    versions = ", ".join(
        f"{n} {_version(n)}" for n in ("mujoco", "numpy", "ompl", "ruckig", "mink")
    )
    return "\n".join(
        [
            f"machine: {cpu}; {os.cpu_count()} CPUs ({usable} usable); {platform.platform()}",
            f"python {platform.python_version()}; {versions}",
            f"load average at start: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} "
            "(other processes share these cores: compare relative numbers)",
        ]
    )


def step_rates(placed: Sequence[PlacedObject], modes: Sequence[str], steps: int) -> list[str]:
    """Steps/s of ``mj_step`` alone at rest for each grasp model (fastest of 3 timings)."""
    lines = [f"{'model':5} {'loop':24} {'steps':>7} {'steps/s':>10} {'us/step':>8} {'ncon':>5}"]
    kind = mujoco.mjtState.mjSTATE_INTEGRATION
    for mode in modes:
        scene = build_scene([p.spec for p in placed], [p.X_WO for p in placed], slip=mode == "slip")
        m, d = scene.model, scene.make_data()
        settle(scene, d)
        state = np.empty(mujoco.mj_stateSize(m, kind))
        mujoco.mj_getState(m, d, state, kind)
        best = {"python loop of mj_step": np.inf, f"mj_step(nstep={steps})": np.inf}
        for _ in range(3):
            mujoco.mj_setState(m, d, state, kind)
            t0 = time.perf_counter()
            for _ in range(steps):
                mujoco.mj_step(m, d)
            best["python loop of mj_step"] = min(
                best["python loop of mj_step"], time.perf_counter() - t0
            )
            mujoco.mj_setState(m, d, state, kind)
            t0 = time.perf_counter()
            mujoco.mj_step(m, d, steps)
            best[f"mj_step(nstep={steps})"] = min(
                best[f"mj_step(nstep={steps})"], time.perf_counter() - t0
            )
        for what, s in best.items():
            rate, us = steps / s, 1e6 * s / steps
            lines.append(f"{mode:5} {what:24} {steps:7d} {rate:10.0f} {us:8.1f} {d.ncon:5d}")
    return lines


def run_scenes(
    modes: Sequence[str],
    objects: Sequence[str],
    scenes: int,
    seed: int,
    rrd_dir: Path | None,
    path_search: str = DEFAULT_PATH_SEARCH,
) -> dict[str, list[SceneResult]]:
    """Run ``scenes`` random scenes per mode (and one more with a recording if ``rrd_dir``)."""
    ik = PandaIK(path_search=path_search)
    out: dict[str, list[SceneResult]] = {}
    for mode in modes:
        for i in range(scenes):
            placed = sample_scene(objects, scene_rng(seed, i))
            out.setdefault(mode, []).append(run_scene(placed, mode=mode, ik=ik, seed=seed + i))
        if rrd_dir is not None:
            placed = sample_scene(objects, scene_rng(seed, 0))
            res = run_scene(placed, mode=mode, ik=ik, seed=seed, rrd_path=rrd_dir / f"{mode}.rrd")
            out[f"{mode} + rrd"] = [res]
    return out


def span_table(runs: dict[str, list[SceneResult]]) -> list[str]:
    """Part 2: seconds per scene and percent of the wall time for each span, one column pair per
    run label."""
    labels = list(runs)
    mean = {lab: {k: float(np.mean([r.timings[k] for r in runs[lab]])) for k in TIMING_SPANS}
            for lab in labels}  # fmt: skip
    wall = {lab: float(np.mean([r.wall_s for r in runs[lab]])) for lab in labels}
    head = f"{'span':16}" + "".join(f" {lab + ' s/scene':>18} {'%':>6}" for lab in labels)
    lines = [head, "-" * len(head)]
    for k in (*TIMING_SPANS, "wall_s"):
        vals = wall if k == "wall_s" else {lab: mean[lab][k] for lab in labels}
        lines.append(
            f"{k:16}"
            + "".join(f" {vals[lab]:18.3f} {100 * vals[lab] / wall[lab]:5.1f}%" for lab in labels)
        )
    for lab in labels:
        steps = float(np.mean([r.steps for r in runs[lab]]))
        lines.append(
            f"{lab}: {len(runs[lab])} scene(s), {steps:.0f} controlled steps per scene, mj_step "
            f"{1e6 * mean[lab]['mj_step_s'] / steps:.1f} us/step, the rest of the control loop "
            f"{1e6 * mean[lab]['other_s'] / steps:.1f} us/step"
        )
    return lines


def wall_over_mj_step(runs: Sequence[SceneResult]) -> float:
    """Mean wall time of the scenes over their mean physics time (``mj_step`` inside the
    controller plus the initial settle)."""
    wall = float(np.mean([r.wall_s for r in runs]))
    return wall / float(np.mean([r.timings["mj_step_s"] + r.timings["settle_s"] for r in runs]))


def cycle_median(runs: Sequence[SceneResult]) -> float:
    """Median robot time per object (``cycle_s``) over the objects that were moved."""
    cycles = [o.cycle_s for r in runs for o in r.objects if o.cycle_s is not None]
    return float(np.median(cycles)) if cycles else float("nan")


def ratio_lines(runs: dict[str, list[SceneResult]]) -> list[str]:
    """Part 3: wall time over physics time and over simulated time, per run label."""
    lines = [f"{'run':12} {'wall s':>8} {'mj_step s':>10} {'sim s':>8} {'wall/mj_step':>13} "
             f"{'wall/sim time':>14} {'cycle s':>8}"]  # fmt: skip
    for lab, rs in runs.items():
        wall = float(np.mean([r.wall_s for r in rs]))
        phys = float(np.mean([r.timings["mj_step_s"] + r.timings["settle_s"] for r in rs]))
        sim = float(np.mean([r.sim_s for r in rs]))
        lines.append(f"{lab:12} {wall:8.3f} {phys:10.3f} {sim:8.2f} {wall_over_mj_step(rs):13.2f} "
                     f"{wall / sim:14.4f} {cycle_median(rs):8.2f}")  # fmt: skip
    lines.append("(physics time: mj_step inside the controller plus the initial settle; cycle s: "
                 "median robot time per object moved)")  # fmt: skip
    return lines


def throughput_lines(
    modes: Sequence[str],
    objects: Sequence[str],
    scenes: int,
    seed: int,
    workers: Sequence[int],
    rates: dict[str, float] | None = None,
    backend: str = "local",
    path_search: str = DEFAULT_PATH_SEARCH,
) -> list[str]:
    """Part 4: trials per minute of :func:`reorient.evaluation.runner.evaluate` per worker count.

    Each run starts from an empty temporary folder, so it includes process start-up (imports and
    the IK model compile in each worker; with Ray, starting the local Ray instance) and the
    pool's tail, as a real evaluation does once. The trials per minute are also stored in
    ``rates`` (by worker count) when given.
    """
    lines = [f"{'backend':7} {'workers':>7} {'scenes':>6} {'trials':>6} {'wall s':>8} "
             f"{'trials/min':>11} {'900 trials in':>14}"]  # fmt: skip
    for k in workers:
        with tempfile.TemporaryDirectory(prefix="reorient_bench_") as tmp:
            t0 = time.perf_counter()
            summary = evaluate(modes, objects, scenes, seed, tmp, workers=k, progress=False,
                               backend=backend, path_search=path_search)  # fmt: skip
            wall = time.perf_counter() - t0
            trials = len(read_rows(Path(tmp) / "trials.jsonl"))
        rate = 60.0 * trials / wall
        if rates is not None:
            rates[str(k)] = rate
        lines.append(f"{backend:7} {k:7d} {summary['scenes']:6d} {trials:6d} {wall:8.1f} "
                     f"{rate:11.1f} {900 / rate:10.1f} min")  # fmt: skip
    return lines


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """The command line (see ``--help``)."""
    p = argparse.ArgumentParser(
        description=(__doc__ or "").split("\n\n")[0],
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--scenes", type=int, default=8, help="scenes per mode (part 2)")
    p.add_argument("--seed", type=int, default=0, help="run seed; scene i is drawn from (seed, i)")
    p.add_argument("--mode", choices=(*PIVOT_MODES, "both"), default="both", help="grasp model")
    p.add_argument("--objects", default=",".join(OBJECT_KINDS), help="kinds, one of each per scene")
    p.add_argument("--rest-steps", type=int, default=5000, help="steps per at-rest timing (part 1)")
    p.add_argument("--eval-scenes", type=int, default=12, help="scenes per mode per worker count")
    p.add_argument("--workers", default="1,2", help="comma-separated worker counts (part 4)")
    p.add_argument(
        "--ray-workers",
        default="2",
        help="CPUs of the local Ray instance, comma-separated (part 4; '' for none)",
    )
    p.add_argument("--no-rrd", action="store_true", help="skip the scene with a Rerun recording")
    p.add_argument("--sections", default=",".join(SECTIONS), help=f"subset of {SECTIONS}")
    p.add_argument("--json", type=Path, default=None, metavar="FILE",
                   help="also write the headline numbers to FILE as JSON")  # fmt: skip
    p.add_argument("--path-search", choices=PATH_SEARCHES, default=DEFAULT_PATH_SEARCH,
                   help="the planner's path search (PandaIK's path_search)")  # fmt: skip
    p.add_argument("--json-key", default=None, metavar="KEY",
                   help="write them under KEY of FILE, keeping its other keys (e.g. 'after', "
                        "beside a 'before' measured on the same machine)")  # fmt: skip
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
    args.ray_workers = [int(w) for w in args.ray_workers.split(",") if w.strip()]
    if args.scenes < 1 or args.eval_scenes < 1 or not args.workers or min(args.workers) < 1:
        p.error("--scenes, --eval-scenes and each worker count must be at least 1")
    return args


def main(argv: Sequence[str] | None = None) -> int:
    """Run the selected parts and print their tables."""
    args = parse_args(argv)
    t_start = time.perf_counter()
    print(machine_report())
    print(f"modes {args.modes}; objects {args.objects}; seed {args.seed}; "
          f"path search {args.path_search}")  # fmt: skip
    report: dict[str, dict[str, float]] = {}
    if "steps" in args.sections:
        print("\n== 1. Raw MuJoCo step rate at rest (scene 0: three objects; dt 2 ms) ==")
        placed = sample_scene(args.objects, scene_rng(args.seed, 0))
        print("\n".join(step_rates(placed, args.modes, args.rest_steps)))
        print("(fastest of 3; ncon: contacts at rest)")
    if "scene" in args.sections:
        print(f"\n== 2. Where a scene's wall time goes ({args.scenes} scene(s) per mode) ==")
        with tempfile.TemporaryDirectory(prefix="reorient_bench_rrd_") as tmp:
            rrd = None if args.no_rrd else Path(tmp)
            runs = run_scenes(
                args.modes, args.objects, args.scenes, args.seed, rrd, args.path_search
            )
        print("\n".join(span_table(runs)))
        print("\n== 3. Wall time over physics time ==")
        print("\n".join(ratio_lines(runs)))
        report["wall_over_mj_step"] = {m: wall_over_mj_step(runs[m]) for m in args.modes}
        report["plan_pivot_s_per_object"] = {
            m: float(np.mean([r.timings["plan_pivot_s"] / len(r.objects) for r in runs[m]]))
            for m in args.modes
        }
        report["cycle_s_median"] = {m: cycle_median(runs[m]) for m in args.modes}
    if "eval" in args.sections:
        print(f"\n== 4. Evaluation throughput ({args.eval_scenes} scene(s) per mode, "
              f"{len(args.objects)} trials per scene) ==")  # fmt: skip
        report["trials_per_min"] = {}
        lines = throughput_lines(
            args.modes, args.objects, args.eval_scenes, args.seed, args.workers,
            report["trials_per_min"], path_search=args.path_search,
        )  # fmt: skip
        if args.ray_workers and find_spec("ray") is None:
            lines.append("ray: not installed (pip install -e '.[ray]'); skipped")
        elif args.ray_workers:
            report["trials_per_min_ray"] = {}
            lines += throughput_lines(
                args.modes, args.objects, args.eval_scenes, args.seed, args.ray_workers,
                report["trials_per_min_ray"], backend="ray", path_search=args.path_search,
            )[1:]  # fmt: skip
        print("\n".join(lines))
        print("(wall includes worker start-up: imports and the IK model compile per process; "
              "with ray also the Ray instance)")  # fmt: skip
    print(f"\nbenchmark wall time {time.perf_counter() - t_start:.0f} s")
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        out: dict = report
        if args.json_key is not None:
            out = json.loads(args.json.read_text()) if args.json.exists() else {}
            out[args.json_key] = {"machine": cpu_model(), **report}
        args.json.write_text(json.dumps(out, indent=2) + "\n")
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
