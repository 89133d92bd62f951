"""Command line: ``python -m reorient demo``, ``evaluate`` and ``report``."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from reorient.evaluation.compare import compare_modes
from reorient.evaluation.report import format_comparison, format_summary
from reorient.evaluation.runner import evaluate, read_rows, select_rows
from reorient.evaluation.stats import summarize
from reorient.geometry.objects import OBJECT_KINDS
from reorient.planning.pivot import PIVOT_MODES
from reorient.rollout.episode import run_scene
from reorient.rollout.recording import verify_recording
from reorient.sim.sampling import sample_scene, scene_rng
from reorient.sim.scene_file import load_scene_file
from reorient.viz.evaluation import write_plots

MODE_CHOICES = (*PIVOT_MODES, "both")  # "both": the two grasp models on the same scenes


def _modes(mode: str) -> list[str]:
    return list(PIVOT_MODES) if mode == "both" else [mode]


def _objects(text: str) -> list[str]:
    kinds = [k.strip() for k in text.split(",") if k.strip()]
    bad = [k for k in kinds if k not in OBJECT_KINDS]
    if bad or not kinds:
        raise argparse.ArgumentTypeError(
            f"unknown object kind(s) {', '.join(bad) or repr(text)}; "
            f"valid: {','.join(OBJECT_KINDS)}"
        )
    return kinds


def _demo(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    placed = sample_scene(args.objects or list(OBJECT_KINDS), scene_rng(args.seed, 0))
    modes = _modes(args.mode)
    print(
        f"{'mode':5} {'object':9} {'edge':>4} {'success':>7} {'tilt deg':>8} {'pos mm':>7} "
        f"{'yaw deg':>7} {'score':>6}  failure"
    )
    outputs = []
    for mode in modes:
        rrd, video = _per_mode(args.rrd, mode, modes), _per_mode(args.video, mode, modes)
        result = run_scene(placed, mode=mode, seed=args.seed, rrd_path=rrd, video_path=video)
        for obj in result.objects:
            m = obj.metrics
            assert m is not None
            detail = f" ({obj.detail})" if obj.detail else ""
            print(
                f"{mode:5} {obj.kind:9} {obj.edge:4d} {m.success!s:>7} {m.tilt_deg:8.2f} "
                f"{1e3 * m.position_error_m:7.1f} {m.yaw_error_deg:7.2f} {m.seed_score:6.1f}  "
                f"{m.failure or '-'}{detail[:160]}"
            )
        print(f"{mode}: simulated {result.sim_s:.1f} s in {result.wall_s:.1f} s wall time")
        if rrd is not None:
            verify_recording(rrd)
            outputs += [f"recording: {rrd} (open with: rerun {rrd})"]
        outputs += [f"video: {video}"] if video else []
    print("\n".join(outputs))
    return 0


def _per_mode(path: str | None, mode: str, modes: list[str]) -> str | None:
    """``runs/demo.rrd`` -> ``runs/demo_slip.rrd`` when several modes share one command."""
    if path is None or len(modes) == 1:
        return path
    root, dot, ext = path.rpartition(".")
    return f"{root}_{mode}.{ext}" if dot else f"{path}_{mode}"


def _evaluate(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    if args.scene is not None and args.objects is not None:
        parser.error("--objects and --scene exclude each other: a scene file names its objects")
    objects = None if args.scene is not None else (args.objects or list(OBJECT_KINDS))
    trials = args.trials if args.trials is not None or args.scene is not None else 50
    try:
        summary = evaluate(
            _modes(args.mode), objects, trials, args.seed, args.out, workers=args.workers,
            progress=not args.no_progress, scene_file=args.scene,
        )  # fmt: skip
    except ValueError as err:  # a malformed scene file, a bad count, a folder of another run
        parser.error(str(err))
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


def _report(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    folder = Path(args.dir)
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
    """The argument parser (subcommands ``demo`` and ``evaluate``)."""
    parser = argparse.ArgumentParser(
        prog="python -m reorient",
        description="Reorient fallen objects upright with a simulated Franka Panda by pivoting.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument(
        "--mode", choices=MODE_CHOICES, default="rigid",
        help="grasp model: rigid, slip (rotational slippage) or both on the same scenes",
    )  # fmt: skip
    common.add_argument(
        "--objects", type=_objects, default=None,
        help=f"comma-separated kinds, one of each per scene (default {','.join(OBJECT_KINDS)})",
    )  # fmt: skip
    common.add_argument("--seed", type=int, default=0, help="seed of the random fallen poses")
    demo = sub.add_parser("demo", parents=[common], help="one scene, printed and recorded")
    demo.add_argument("--rrd", default="runs/demo.rrd", help="Rerun recording to write")
    demo.add_argument("--video", default=None, help="also render an MP4 of the rollout here")
    ev = sub.add_parser("evaluate", parents=[common], help="success rate over random scenes")
    ev.add_argument(
        "--trials", type=int, default=None,
        help="number of scenes (default 50; with --scene, all scenes of the file)",
    )  # fmt: skip
    ev.add_argument(
        "--scene", default=None, metavar="FILE",
        help="run the explicit scenes of this JSON file (format: reorient/sim/scene_file.py)",
    )  # fmt: skip
    ev.add_argument("--out", default="runs/evaluate", help="output folder")
    ev.add_argument("--workers", type=int, default=1, help="parallel processes")
    ev.add_argument("--no-progress", action="store_true", help="no progress bar")
    ev.add_argument("--no-plots", action="store_true", help="do not write DIR/plots/*.png")
    ev.add_argument("--markdown", action="store_true", help="print the table as Markdown")
    rep = sub.add_parser(
        "report", help="print the results table of an evaluation folder (and redraw its plots)"
    )
    rep.add_argument("dir", help="folder holding trials.jsonl, e.g. data/results/study")
    rep.add_argument("--markdown", action="store_true", help="print the table as Markdown")
    rep.add_argument("--plots", action="store_true", help="also write DIR/plots/*.png")
    rep.add_argument(
        "--compare", action="store_true",
        help="also compare the grasp models pose for pose (a --mode both run)",
    )  # fmt: skip
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``python -m reorient`` and the ``reorient`` script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    commands = {"demo": _demo, "evaluate": _evaluate, "report": _report}
    return commands[args.command](args, parser)


if __name__ == "__main__":
    sys.exit(main())
