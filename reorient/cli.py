"""Command line: ``python -m reorient demo``, ``evaluate``, ``sweep`` and ``report``.

Bad input gets one line on stderr naming the flag, what was wrong and what is valid, and exit
status 2; Ctrl-C stops cleanly (status 130), saying what was kept.
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import os
import sys
import textwrap
from collections import Counter
from collections.abc import Sequence
from importlib.util import find_spec
from pathlib import Path
from typing import Any

import numpy as np

from reorient.evaluation.compare import compare_modes
from reorient.evaluation.dataset import CANDIDATES_FILE, load_columns, write_npz
from reorient.evaluation.report import format_comparison, format_summary
from reorient.evaluation.runner import BACKENDS, evaluate, read_rows, select_rows
from reorient.evaluation.stats import summarize
from reorient.evaluation.sweep import format_sweep, sweep
from reorient.geometry.objects import ALL_KINDS, OBJECT_KINDS, YCB_KINDS
from reorient.perception.estimate import SEGMENTERS
from reorient.perception.perceive import PERCEPTION_SOURCES, PerceptionConfig
from reorient.planning.critic import Critic, load_critic
from reorient.planning.ik import DEFAULT_PATH_SEARCH, PATH_SEARCHES, PandaIK
from reorient.planning.pivot import PIVOT_MODES, PlanningFailure
from reorient.rollout.episode import run_scene
from reorient.rollout.export import export_plan, load_plan, replay_plan, write_plan
from reorient.rollout.progress import ProgressBar
from reorient.rollout.recording import rerun_executable, verify_recording
from reorient.rollout.video import VIDEO_FPS, VIDEO_SIZE
from reorient.sim.physics import FACTORS
from reorient.sim.randomize import Randomization, load_randomization
from reorient.sim.sampling import (
    CLEARANCE,
    INITIAL_POSES,
    MAX_OBJECTS,
    UNKNOWN_PREFIX,
    sample_scene,
    scene_rng,
    split_unknown,
)
from reorient.sim.scene_file import load_scene_file
from reorient.viz.critic import plot_reliability
from reorient.viz.evaluation import write_plots
from reorient.viz.sweep import write_sweep_plot

MODE_CHOICES = (*PIVOT_MODES, "both")  # "both": the two grasp models on the same scenes
#: Width of the demo's table and wrapped details [characters].
WIDTH = 100
#: What the demo's columns mean, printed under its table.
DEMO_LEGEND = (
    "edge: the box edge pivoted about (0-11); upright: the success test; tilt, pos, yaw: final "
    "errors against the planned goal; score: the seed report's pose score (0-100); cycle: robot "
    "time from approach to retreat [s]; '-': the object was never moved"
)


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line (no usage block) and exit status 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message}\n")


def _non_negative(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be 0 or more, got {value}")
    return value


def _positive(text: str) -> int:
    value = _non_negative(text)
    if value == 0:
        raise argparse.ArgumentTypeError("must be at least 1, got 0")
    return value


def _check_writable(
    parser: argparse.ArgumentParser, flag: str, path: str | None, folder: bool
) -> None:
    """Refuse, before anything runs, an output path that cannot be written."""
    if path is None:
        return
    target = Path(path) if folder else Path(path).parent
    try:
        target.mkdir(parents=True, exist_ok=True)
        probe = target / f".reorient-write-test-{os.getpid()}"
        probe.touch()
        probe.unlink()
    except OSError as err:
        parser.error(f"{flag} {path}: cannot write there ({err.strerror or err}); choose a "
                     "writable path")  # fmt: skip


def _modes(mode: str) -> list[str]:
    return list(PIVOT_MODES) if mode == "both" else [mode]


def _objects(text: str) -> list[str]:
    kinds = [k.strip() for k in text.split(",") if k.strip()]
    bad = [k for k in kinds if split_unknown(k)[0] not in ALL_KINDS]
    if bad or not kinds:
        raise argparse.ArgumentTypeError(
            f"unknown object kind(s) {', '.join(bad) or repr(text)}; valid: {','.join(ALL_KINDS)}"
            f", each also as {UNKNOWN_PREFIX}<kind> (its kind not told to the robot)"
        )
    if len(kinds) > MAX_OBJECTS:
        raise argparse.ArgumentTypeError(
            f"{len(kinds)} objects listed; a scene holds at most {MAX_OBJECTS}"
        )
    return kinds


def _gap(text: str) -> float:
    try:
        gap = float(text)
    except ValueError:
        gap = float("nan")
    if not (math.isfinite(gap) and gap >= 0.0):
        raise argparse.ArgumentTypeError(f"expected a gap >= 0 in metres, e.g. 0.005; got {text!r}")
    return gap


def _num(value: float, scale: float, digits: int, moved: bool) -> str:
    return f"{scale * value:.{digits}f}" if moved else "-"


def _load_critic(args: argparse.Namespace, parser: argparse.ArgumentParser) -> Critic | None:
    """The ``--critic`` file's critic (None without one); a bad file is a usage error."""
    if args.critic is None:
        return None
    try:
        return load_critic(args.critic)
    except (FileNotFoundError, ValueError) as err:
        parser.error(f"--critic: {err}")


def _demo(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    modes = ["slip", "rigid"] if args.mode == "both" else [args.mode]
    for mode in modes:
        _check_writable(parser, "--rrd", _per_mode(args.rrd, mode, modes), folder=False)
        _check_writable(parser, "--video", _per_mode(args.video, mode, modes), folder=False)
    try:
        placed = sample_scene(
            args.objects or list(OBJECT_KINDS), scene_rng(args.seed, 0), initial=args.initial,
            min_gap=args.min_gap,
        )  # fmt: skip
    except ValueError as err:  # too many objects, or they cannot be placed that far apart
        parser.error(str(err))
    perception = _perception(args, parser)
    try:  # as evaluate refuses it: one line, exit 2
        perception.check_kinds([p.spec.kind for p in placed])
    except ValueError as err:
        parser.error(str(err))
    w = max(8, *(len(p.spec.kind) for p in placed))  # the object column, as wide as its names
    head = (f"{'mode':5} {'object':{w}} {'edge':>4} {'upright':>7} {'tilt deg':>8} {'pos mm':>6} "
            f"{'yaw deg':>7} {'score':>5} {'cycle s':>7}  result")  # fmt: skip
    print(head)
    print("-" * len(head))
    outputs, totals, details = [], [], []
    ik = PandaIK(path_search=args.path_search)
    critic = _load_critic(args, parser)
    for mode in modes:
        rrd, video = _per_mode(args.rrd, mode, modes), _per_mode(args.video, mode, modes)
        result = run_scene(
            placed, mode=mode, ik=ik, seed=args.seed, rrd_path=rrd, video_path=video,
            progress=ProgressBar(f"{mode:5}"), perception=perception, critic=critic,
        )  # fmt: skip
        for obj in result.objects:
            m = obj.metrics
            assert m is not None
            moved = obj.pivot_trace is not None
            cycle = "-" if obj.cycle_s is None else f"{obj.cycle_s:.1f}"
            print(
                f"{mode:5} {obj.kind:{w}} {obj.edge if obj.edge >= 0 else '-':>4} "
                f"{'yes' if m.success else 'no':>7} {_num(m.tilt_deg, 1.0, 2, moved):>8} "
                f"{_num(m.position_error_m, 1e3, 1, moved):>6} "
                f"{_num(m.yaw_error_deg, 1.0, 2, moved):>7} {_num(m.seed_score, 1.0, 1, moved):>5} "
                f"{cycle:>7}  {m.failure or 'ok'}"
            )
            if obj.detail:
                details.append(f"{mode} {obj.kind} ({m.failure}): {obj.detail}")
        ok = sum(bool(o.metrics and o.metrics.success) for o in result.objects)
        fails: dict[str, int] = {}
        for o in result.objects:
            if o.metrics is not None and not o.metrics.success:
                fails[o.metrics.failure] = fails.get(o.metrics.failure, 0) + 1
        why = ", ".join(f"{v} {k}" for k, v in sorted(fails.items()))
        totals.append(f"{mode}: {ok}/{len(result.objects)} upright" + (f" ({why})" if why else ""))
        outputs.append(f"{mode}: simulated {result.sim_s:.1f} s in {result.wall_s:.1f} s")
        if rrd is not None:
            verify_recording(rrd)
            outputs.append(f"recording: {rrd}")
        if video:
            outputs.append(f"video: {video}")
    print("\n".join(textwrap.wrap(DEMO_LEGEND, WIDTH)))
    for line in details:
        print(textwrap.fill(line, WIDTH, subsequent_indent="    "))
    print("\n".join(outputs))
    if args.rrd is not None:
        viewer = os.path.relpath(rerun_executable()) if _under_cwd(rerun_executable()) else "rerun"
        print(f"open a recording with: {viewer} {_per_mode(args.rrd, modes[0], modes)}")
    print("; ".join(totals))
    return 0


def _under_cwd(path: str) -> bool:
    try:
        Path(path).resolve().relative_to(Path.cwd().resolve())
    except ValueError:
        return False
    return True


def _per_mode(path: str | None, mode: str, modes: list[str]) -> str | None:
    """``runs/demo.rrd`` -> ``runs/demo_slip.rrd`` when several modes share one command."""
    if path is None or len(modes) == 1:
        return path
    root, dot, ext = path.rpartition(".")
    return f"{root}_{mode}.{ext}" if dot else f"{path}_{mode}"


def _randomization(args: argparse.Namespace, parser: argparse.ArgumentParser) -> Randomization:
    """The ``--randomize`` spec (nominal without one), and the backend's flags checked."""
    if args.address is not None and args.backend != "ray":
        parser.error("--address joins a Ray cluster: it needs --backend ray")
    if args.backend == "ray" and find_spec("ray") is None:
        parser.error("--backend ray: Ray is not installed; pip install -e '.[ray]' (or "
                     "--backend local)")  # fmt: skip
    if args.randomize is None:
        return Randomization()
    try:
        return load_randomization(args.randomize)
    except ValueError as err:
        parser.error(f"--randomize {err}")
    raise AssertionError  # parser.error exits


def _perception(args: argparse.Namespace, parser: argparse.ArgumentParser) -> PerceptionConfig:
    """The ``--perception``, ``--segmentation`` and ``--depth-noise`` settings, checked."""
    try:
        return PerceptionConfig(args.perception, args.segmentation, args.depth_noise)
    except ValueError as err:
        parser.error(f"--depth-noise: {err}")


def _interrupted(folder: Path, seed: int) -> int:
    rows = read_rows(folder / "trials.jsonl")
    done = len({(r["mode"], r["scene"]) for r in rows if r.get("seed") == seed})
    print(f"\ninterrupted: {done} scene rollouts are saved in {folder}; run the same "
          "command to resume", file=sys.stderr)  # fmt: skip
    return 130


def _evaluated(
    args: argparse.Namespace, parser: argparse.ArgumentParser, candidates: bool = False
) -> tuple[dict, int | None] | int:
    """``evaluate`` with the command line's arguments: its summary and the number of scenes, or
    the exit status of an interrupted run."""
    if args.scene is not None and args.objects is not None:
        parser.error("--objects and --scene exclude each other: a scene file names its objects")
    objects = None if args.scene is not None else (args.objects or list(OBJECT_KINDS))
    trials = args.trials if args.trials is not None or args.scene is not None else 50
    _check_writable(parser, "--out", args.out, folder=True)
    randomization = _randomization(args, parser)
    try:
        summary = evaluate(
            _modes(args.mode), objects, trials, args.seed, args.out, workers=args.workers,
            progress=not args.no_progress, scene_file=args.scene, randomization=randomization,
            backend=args.backend, address=args.address, perception=_perception(args, parser),
            initial=args.initial, path_search=args.path_search, min_gap=args.min_gap,
            candidates=candidates, critic=args.critic,
        )  # fmt: skip
    except ValueError as err:  # a malformed scene file, a bad count, a folder of another run
        parser.error(str(err))
    except KeyboardInterrupt:
        return _interrupted(Path(args.out), args.seed)
    return summary, trials


def _dataset(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    done = _evaluated(args, parser, candidates=True)
    if isinstance(done, int):
        return done
    summary, _ = done
    npz = write_npz(args.out)
    cols = load_columns(args.out)
    verdicts = Counter(cols["verdict"].tolist())
    executed = cols["executed"]
    ok = int(np.sum(cols["success"][executed]))
    print(format_summary(summary))
    print(f"{len(cols['verdict'])} candidates over {summary['scenes']} scene rollouts: "
          + ", ".join(f"{v} {n}" for v, n in sorted(verdicts.items()))
          + f"; {int(executed.sum())} executed, {ok} of them stood their object up")  # fmt: skip
    print(f"wrote {args.out}/{CANDIDATES_FILE}, {npz}, {args.out}/trials.jsonl")
    return 0


def _evaluate(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    done = _evaluated(args, parser)
    if isinstance(done, int):
        return done
    summary, trials = done
    if not args.no_plots:
        out = Path(args.out)
        n = trials if trials is not None else len(load_scene_file(args.scene))
        rows = select_rows(read_rows(out / "trials.jsonl"), args.seed, n, _modes(args.mode))
        write_plots(rows, summary, out / "plots")
    print(format_summary(summary, markdown=args.markdown))
    print(f"scenes {summary['scenes']}, wall {summary['wall_s']} s, simulated {summary['sim_s']} s")
    plots = "" if args.no_plots else f", {args.out}/plots/*.png"
    print(f"wrote {args.out}/trials.jsonl, {args.out}/summary.json{plots}")
    return 0


def _values(text: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated numbers, e.g. 0.2,0.5,1.0; got {text!r}"
        ) from None
    if not values:
        raise argparse.ArgumentTypeError("give at least one value")
    return values


def _sweep(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    _check_writable(parser, "--out", args.out, folder=True)
    randomization = _randomization(args, parser)
    try:
        result = sweep(
            args.factor, args.values, _modes(args.mode), args.objects or list(OBJECT_KINDS),
            args.trials, args.seed, args.out, workers=args.workers,
            progress=not args.no_progress, randomization=randomization, backend=args.backend,
            address=args.address, perception=_perception(args, parser), initial=args.initial,
            path_search=args.path_search, min_gap=args.min_gap, critic=args.critic,
        )  # fmt: skip
    except ValueError as err:  # a value out of range, a folder of another run or sweep
        parser.error(str(err))
    except KeyboardInterrupt:
        print(f"\ninterrupted: the finished values and scenes are saved in {args.out}; run the "
              "same command to resume", file=sys.stderr)  # fmt: skip
        return 130
    plot = write_sweep_plot(result, Path(args.out) / "sweep.png")
    print(format_sweep(result))
    print(f"wall {result['wall_s']} s; wrote {args.out}/sweep.json, {plot}")
    return 0


def _report(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    folder = Path(args.dir)
    if (folder / "sweep.json").exists():  # a sweep: its table, from sweep.json
        print(format_sweep(json.loads((folder / "sweep.json").read_text()), args.markdown))
        return 0
    rows = read_rows(folder / "trials.jsonl")
    if not rows:
        parser.error(f"{folder / 'trials.jsonl'} holds no trials (run evaluate first)")
    summary = summarize(rows)
    stored = folder / "summary.json"
    if stored.exists():
        old = json.loads(stored.read_text())
        summary["wall_s"], summary["run"] = old.get("wall_s"), old.get("run")
    print(format_summary(summary, markdown=args.markdown))
    print(f"{summary['scenes']} scene rollouts, {summary['sim_s']} s simulated")
    if args.compare:
        try:
            print(format_comparison(compare_modes(rows)))
        except ValueError as err:  # e.g. one grasp model only
            parser.error(f"--compare: {err}")
    if args.plots:
        paths = write_plots(rows, summary, folder / "plots")
        print("wrote " + ", ".join(str(p) for p in paths))
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (subcommands ``demo``, ``evaluate``, ``dataset``, ``sweep``,
    ``report``, ``export`` and ``replay``)."""
    parser = _Parser(
        prog="python -m reorient",
        description="Reorient fallen objects upright with a simulated Franka Panda by pivoting.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    common = _common_options()
    demo = sub.add_parser("demo", parents=[common], help="one scene, printed and recorded")
    demo.set_defaults(mode="both")
    demo.add_argument(
        "--rrd", default="runs/demo.rrd",
        help="Rerun recording to write (with --mode both: one per mode, e.g. runs/demo_slip.rrd "
        "and runs/demo_rigid.rrd)",
    )  # fmt: skip
    demo.add_argument(
        "--video", default=None,
        help=f"also render an MP4 of the rollout here, {VIDEO_FPS} frames per simulated second at "
        f"{VIDEO_SIZE[0]} x {VIDEO_SIZE[1]} px (with --mode both: NAME_slip.mp4 and "
        "NAME_rigid.mp4)",
    )  # fmt: skip
    run_opts = _run_options()
    ev = sub.add_parser(
        "evaluate", parents=[common, run_opts], help="success rate over random scenes"
    )
    ev.add_argument(
        "--trials", type=_positive, default=None,
        help="number of scenes (default 50; with --scene, all scenes of the file)",
    )  # fmt: skip
    ev.add_argument(
        "--scene", default=None, metavar="FILE",
        help="run the explicit scenes of this JSON file (format: reorient/sim/scene_file.py)",
    )  # fmt: skip
    ev.add_argument("--out", default="runs/evaluate", help="output folder")
    ev.add_argument("--no-plots", action="store_true", help="do not write DIR/plots/*.png")
    ev.add_argument("--markdown", action="store_true", help="print the table as Markdown")
    _add_dataset(sub, common, run_opts)
    sw = sub.add_parser(
        "sweep", parents=[common, run_opts],
        help="one physics factor over its values: an evaluation per value, success curves",
    )  # fmt: skip
    sw.add_argument("--factor", required=True, choices=FACTORS, metavar="NAME",
                    help="the factor: " + ", ".join(FACTORS))  # fmt: skip
    sw.add_argument("--values", required=True, type=_values, metavar="V1,V2,...",
                    help="its values, comma-separated")  # fmt: skip
    sw.add_argument("--trials", type=_positive, default=100, help="scenes per value (default 100)")
    sw.add_argument("--out", default="runs/sweep", help="output folder (one folder per value)")
    rep = sub.add_parser(
        "report", help="print the results table of an evaluation folder (and redraw its plots)"
    )
    rep.add_argument(
        "dir", help="folder holding trials.jsonl (e.g. data/results/study) or a sweep's sweep.json"
    )
    rep.add_argument("--markdown", action="store_true", help="print the table as Markdown")
    rep.add_argument("--plots", action="store_true", help="also write DIR/plots/*.png")
    rep.add_argument(
        "--compare", action="store_true",
        help="also compare the grasp models pose for pose (a --mode both run)",
    )  # fmt: skip
    ex = sub.add_parser(
        "export", help="one object's motion at 1 kHz with its gripper commands, for a real arm"
    )
    ex.add_argument("--scene", default=None, metavar="FILE",
                    help="a scene file (default: the random scene of --seed)")  # fmt: skip
    ex.add_argument("--scene-index", type=_non_negative, default=0,
                    help="which scene of the file, or which random scene (default 0)")  # fmt: skip
    ex.add_argument("--object", type=_non_negative, default=0, help="object index (default 0)")
    ex.add_argument("--objects", type=_objects, default=None,
                    help=f"a random scene's kinds (default {','.join(OBJECT_KINDS)})")  # fmt: skip
    ex.add_argument("--seed", type=_non_negative, default=0, help="seed of the random scene")
    ex.add_argument("--mode", choices=PIVOT_MODES, default="slip", help="grasp model")
    ex.add_argument("--out", default="runs/plan.json", help="the plan file to write")
    rp = sub.add_parser(
        "replay", help="execute an exported plan open-loop in simulation and judge its object"
    )
    rp.add_argument("plan", help="a plan written by export")
    _add_critic(sub)
    return parser


def _add_dataset(sub: Any, common: _Parser, run_opts: _Parser) -> None:
    """The ``dataset`` subcommand: evaluate's options, its own output folder."""
    ds = sub.add_parser(
        "dataset", parents=[common, run_opts],
        help="evaluate's scenes, with a learning record of every grasp candidate considered",
    )  # fmt: skip
    ds.add_argument(
        "--trials", type=_positive, default=None,
        help="number of scenes (default 50; with --scene, all scenes of the file)",
    )  # fmt: skip
    ds.add_argument("--scene", default=None, metavar="FILE",
                    help="run the explicit scenes of this JSON file")  # fmt: skip
    ds.add_argument(
        "--out", default="runs/dataset",
        help="output folder: candidates.jsonl and candidates.npz beside evaluate's files",
    )  # fmt: skip


def _export(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    _check_writable(parser, "--out", args.out, folder=False)
    if args.scene is not None:
        if args.objects is not None:
            parser.error("--objects and --scene exclude each other: a scene file names its objects")
        try:
            scenes = load_scene_file(args.scene)
        except ValueError as err:
            parser.error(str(err))
        if args.scene_index >= len(scenes):
            parser.error(f"--scene-index {args.scene_index}: {args.scene} holds {len(scenes)}")
        placed = scenes[args.scene_index]
    else:
        placed = sample_scene(args.objects or list(OBJECT_KINDS),
                              scene_rng(args.seed, args.scene_index))  # fmt: skip
    try:
        plan = export_plan(placed, args.object, args.mode, seed=args.seed)
    except PlanningFailure as err:
        print(f"no plan for object {args.object}: {err.reason}: {err.detail}", file=sys.stderr)
        return 1
    except ValueError as err:
        parser.error(str(err))
    write_plan(plan, args.out)
    seg = plan["limits"]["segments"]
    checks = ", ".join(f"{k} {'ok' if v['ok'] else 'BREAKS A LIMIT'} ({v['worst']})"
                       for k, v in seg.items())  # fmt: skip
    total = sum(s.get("duration_s", 0.0) for s in plan["segments"])
    print(f"wrote {args.out}: object {args.object} ({placed[args.object].spec.label()}), "
          f"{args.mode}, {total:.2f} s of joint motion at 1 kHz; limits: {checks}")  # fmt: skip
    return 0


def _replay(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    try:
        plan = load_plan(args.plan)
    except ValueError as err:
        parser.error(str(err))
    m = replay_plan(plan)
    result = "ok" if m.success else m.failure
    print(f"replayed {args.plan} open-loop: object {plan['object_index']} {result}, tilt "
          f"{m.tilt_deg:.1f} deg, {1e3 * m.position_error_m:.1f} mm from its goal")  # fmt: skip
    return 0 if m.success else 1


def _common_options() -> _Parser:
    """The options of every subcommand that runs scenes (``demo``, ``evaluate``, ``sweep``)."""
    common = _Parser(add_help=False)
    common.add_argument(
        "--mode", choices=MODE_CHOICES, default="rigid",
        help="grasp model: rigid, slip (rotational slippage) or both on the same scenes "
        "(default: rigid; demo: both)",
    )  # fmt: skip
    common.add_argument(
        "--objects", type=_objects, default=None,
        help=f"comma-separated kinds, one object per entry, a kind listed twice giving two, at "
        f"most {MAX_OBJECTS} (default {','.join(OBJECT_KINDS)}; also the YCB scans "
        f"{','.join(YCB_KINDS)}); {UNKNOWN_PREFIX}<kind> hides an object's kind from the robot, "
        "which plans from the hull of what it sees (needs --perception depth)",
    )  # fmt: skip
    common.add_argument(
        "--critic", default=None, metavar="FILE",
        help="order each plan's grasp candidates by this learned critic (python -m reorient "
        "train); every check still decides which are feasible",
    )  # fmt: skip
    common.add_argument(
        "--min-gap", type=_gap, default=CLEARANCE, metavar="M",
        help=f"least gap between a random scene's objects' footprints [m] (default {CLEARANCE:g}; "
        "0.005 for a crowded table); the robot base keeps its own 0.02",
    )  # fmt: skip
    common.add_argument(
        "--seed", type=_non_negative, default=0, help="seed of the random fallen poses (>= 0)"
    )
    common.add_argument(
        "--initial", choices=INITIAL_POSES, default="lying",
        help="how the random scenes' objects lie: lying (fallen on a side, one pivot from "
        "upright) or stable (any resting pose by its probability: upside down and flat too); "
        "either way every object is planned through its pivot graph, and a pose from which no "
        "graspable plan leads is unreachable",
    )  # fmt: skip
    common.add_argument(
        "--path-search", choices=PATH_SEARCHES, default=DEFAULT_PATH_SEARCH,
        help="how a grasp's path is searched: grid (the default: every grasp screened in closed "
        "form, then the local IK, and where it fails the shortest path over the analytic IK "
        "grid of q7 values and arm branches, the local IK following from its grasp "
        "configuration) or local (a warm-started IK from a few seeds only, the planner before "
        "the grid search)",
    )  # fmt: skip
    common.add_argument(
        "--perception", choices=PERCEPTION_SOURCES, default="truth",
        help="where the planner's object poses come from: truth (the simulator) or depth (the "
        "overhead depth camera, and the wrist camera where a grasp is at the gripper's limit: "
        "segmented points, boxes and registered scans, looked at again after each pivot)",
    )  # fmt: skip
    common.add_argument(
        "--segmentation", choices=SEGMENTERS, default="geometric",
        help="with --perception depth: geometric (points above the table clustered, no "
        "simulator labels) or render (the renderer's object labels, privileged)",
    )  # fmt: skip
    common.add_argument(
        "--depth-noise", type=float, default=1.0, metavar="MM",
        help="with --perception depth: standard deviation of the depth noise at 1 m [mm], "
        "growing with depth squared (default 1)",
    )  # fmt: skip
    return common


def _run_options() -> _Parser:
    """The options of a run of many scenes (``evaluate``, ``sweep``)."""
    run_opts = _Parser(add_help=False)  # the options of a run of many scenes
    run_opts.add_argument("--workers", type=_positive, default=1, help="parallel processes")
    run_opts.add_argument("--no-progress", action="store_true", help="no progress bar")
    run_opts.add_argument(
        "--randomize", default=None, metavar="FILE",
        help="draw each scene's physics factors from this TOML or JSON spec (format: "
        "reorient/sim/randomize.py; factors: " + ", ".join(FACTORS) + ")",
    )  # fmt: skip
    run_opts.add_argument(
        "--backend", choices=BACKENDS, default="local",
        help="where scenes run: local (a process pool of --workers) or ray (Ray tasks; "
        "pip install -e '.[ray]')",
    )  # fmt: skip
    run_opts.add_argument(
        "--address", default=None,
        help="with --backend ray: the Ray cluster to join (auto, or HEAD_IP:6379 from "
        "'ray start --head'); default: a local Ray instance with --workers CPUs",
    )  # fmt: skip
    return run_opts


def _add_critic(sub: Any) -> None:
    """The ``train`` and ``report-critic`` subcommands."""
    tr = sub.add_parser("train", help="fit the critic of grasp candidates on learning records")
    tr.add_argument("--data", action="append", required=True, metavar="DIR",
                    help="a folder written by dataset (repeat for several)")  # fmt: skip
    tr.add_argument("--out", default="runs/critic.joblib", help="the critic file to write")
    tr.add_argument("--seed", type=_non_negative, default=0, help="seed of the boosting")
    rc = sub.add_parser(
        "report-critic", help="the critic's AUROC, Brier score and reliability on held-out records"
    )
    rc.add_argument("--data", action="append", required=True, metavar="DIR",
                    help="a folder written by dataset (repeat for several)")  # fmt: skip
    rc.add_argument(
        "--critic", default=None, metavar="FILE",
        help="judge this critic on the records (default: cross-validate by seed, or by scene, "
        "and leave each kind out)",
    )  # fmt: skip
    rc.add_argument("--out", default=None, metavar="DIR",
                    help="also write DIR/critic_report.json and DIR/reliability.png")  # fmt: skip
    rc.add_argument("--seed", type=_non_negative, default=0, help="seed of the boosting")


def _critic_tools() -> Any:
    """:mod:`reorient.evaluation.critic_report`, loaded on first use: scikit-learn takes about a
    second to import, which no other command needs."""
    return importlib.import_module("reorient.evaluation.critic_report")


def _train(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    _check_writable(parser, "--out", args.out, folder=False)
    try:
        critic = _critic_tools().train(args.data, args.out, seed=args.seed)
    except ValueError as err:
        parser.error(str(err))
    heads = critic.about["heads"]
    print(f"trained on {critic.about['records']} records of {', '.join(args.data)}: "
          + "; ".join(f"{h} {c['examples']} examples, {c['positives']} positive"
                      for h, c in heads.items()))  # fmt: skip
    print(f"wrote {args.out}")
    return 0


def _report_critic(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    critic, tools = _load_critic(args, parser), _critic_tools()
    try:
        report = tools.held_out_report(args.data, critic, seed=args.seed)
    except ValueError as err:
        parser.error(str(err))
    print(tools.format_report(report))
    if args.out is not None:
        _check_writable(parser, "--out", args.out, folder=True)
        path = tools.write_report(report, args.out)
        plot = plot_reliability(report, Path(args.out) / "reliability.png")
        print(f"wrote {path}, {plot}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``python -m reorient`` and the ``reorient`` script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    commands = {"demo": _demo, "evaluate": _evaluate, "dataset": _dataset, "sweep": _sweep,
                "report": _report, "export": _export, "replay": _replay, "train": _train,
                "report-critic": _report_critic}  # fmt: skip
    try:
        return commands[args.command](args, parser)
    except KeyboardInterrupt:
        print("\ninterrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
