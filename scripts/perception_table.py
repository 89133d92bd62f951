"""Ground truth against depth perception on the same scenes: the README's perception tables.

Reads the slip rows of a ground-truth evaluation and of a depth-perception one made with the same
seed (the same scenes), keeps the scenes both have, and prints, per object class, the success of
each with its Wilson interval (over the objects that are neither upright nor unreachable at the
start: the same objects in both), the median final position error over the objects moved, the
medians of the estimate errors, how often the up axis (a bottle's cap) was right, and how often
the robot's own check after its pivot agreed with the judgement, and how many objects were planned
from a second look with the wrist camera. Either folder may hold one evaluation or several in
subfolders of the same names (an any-object study's sets). With ``--noise DIR`` it also
prints success against depth noise and segmenter from the folders ``DIR/<segmentation>_<mm>mm``.

Usage::

    .venv/bin/python scripts/perception_table.py data/results/study data/results/perception \\
        --noise data/results/perception_noise
    .venv/bin/python scripts/perception_table.py data/results/any_object \\
        data/results/any_object_depth
    .venv/bin/python scripts/perception_table.py data/results/any_object_depth \\
        data/results/unknown_object --names known,unknown
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

import numpy as np

from reorient.evaluation.runner import read_rows
from reorient.evaluation.stats import UP_RIGHT_DEG, wilson_interval
from reorient.geometry.objects import ALL_KINDS, OBJECT_KINDS
from reorient.rollout.judge import EXCLUDED_LABELS


def _runs(folder: Path) -> list[Path]:
    """``folder`` if it holds an evaluation, else its subfolders that do (an any-object study's
    sets), by name."""
    if any(folder.glob("trials.jsonl*")):
        return [folder]
    return sorted(q for q in folder.iterdir() if q.is_dir() and any(q.glob("trials.jsonl*")))


def _slip(folder: Path) -> dict[tuple[str, int, int], dict]:
    """The slip rows of the evaluation in ``folder`` (or of each subfolder's: :func:`_runs`), by
    (set, scene, object index)."""
    return {
        (run.name if run != folder else "", r["scene"], r["object_index"]): r
        for run in _runs(folder)
        for r in read_rows(run / "trials.jsonl")
        if r["mode"] == "slip"
    }


def _kinds(rows: list[dict]) -> list[str]:
    """The object kinds in ``rows``, in the registry's order."""
    seen = {r["object"] for r in rows}
    return [k for k in ALL_KINDS if k in seen]


def _rate(rows: list[dict]) -> str:
    n, k = len(rows), sum(bool(r["success"]) for r in rows)
    lo, hi = wilson_interval(k, n)
    return f"{k}/{n} ({100 * k / n:.1f}%) [{100 * lo:.1f}, {100 * hi:.1f}]" if n else "-"


def _med(rows: list[dict], key: str, scale: float = 1.0) -> str:
    vals = [r[key] for r in rows if r.get(key) is not None]
    return f"{scale * np.median(vals):.1f}" if vals else "-"


def _moved(rows: list[dict]) -> list[dict]:
    """The rows of objects the robot moved (an executed pivot; rows from before ``pivots`` was a
    key: a cycle time): one never moved is 0 mm from its own goal."""
    return [r for r in rows if (r["pivots"] if "pivots" in r else r.get("cycle_s") is not None)]


def main() -> int:
    p = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    p.add_argument("truth", type=Path, help="evaluation folder with --perception truth")
    p.add_argument("depth", type=Path, help="evaluation folder with --perception depth")
    p.add_argument("--noise", type=Path, default=None, help="folder of <seg>_<mm>mm evaluations")
    p.add_argument("--names", default="truth,depth",
                   help="the two columns' names (e.g. known,unknown: a depth run against one "
                   "with the kinds hidden, unknown:<kind>)")  # fmt: skip
    args = p.parse_args()
    names = args.names.split(",")
    if len(names) != 2:
        p.error(f"--names takes two comma-separated names, got {args.names!r}")
    a, b = names
    truth, depth = _slip(args.truth), _slip(args.depth)
    keys = sorted(set(truth) & set(depth))
    scenes = len({(a, s) for a, s, _ in keys})
    print(f"{scenes} scenes in both (slip); the {b} run's failures by label in the last column\n")
    print(f"| object | {a}: success [95% CI] | {b}: success [95% CI] | "
          f"pos mm (moved) {a} / {b} | centre mm | yaw deg | up deg | up right | turn deg | "
          "extent mm | second looks | "
          f"own check agrees | {b} failures |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for kind in _kinds([truth[k] for k in keys]):
        ks = [k for k in keys if truth[k]["object"] == kind]
        ks = [k for k in ks if truth[k]["failure"] not in EXCLUDED_LABELS
              and depth[k]["failure"] not in EXCLUDED_LABELS]  # fmt: skip
        if not ks:
            continue
        t, d = [truth[k] for k in ks], [depth[k] for k in ks]
        ups = [r["est_up_error_deg"] for r in d if r.get("est_up_error_deg") is not None]
        right = f"{100 * np.mean(np.array(ups) <= UP_RIGHT_DEG):.1f}%" if ups else "-"
        checks = [r for r in d if r.get("perceived_success") is not None]
        agree = (f"{100 * np.mean([r['perceived_success'] == r['success'] for r in checks]):.1f}%"
                 if checks else "-")  # fmt: skip
        fails: dict[str, int] = {}
        for r in d:
            if not r["success"]:
                fails[r["failure"]] = fails.get(r["failure"], 0) + 1
        why = ", ".join(f"{v} {k}" for k, v in sorted(fails.items())) or "-"
        looks = sum((r.get("looks") or 0) > 1 for r in d)
        pos = " / ".join(_med(_moved(x), "position_error_m", 1e3) for x in (t, d))
        centre = _med(d, "est_center_error_m", 1e3)
        print(f"| {kind} | {_rate(t)} | {_rate(d)} | {pos} | {centre} | "
              f"{_med(d, 'est_yaw_error_deg')} | {_med(d, 'est_up_error_deg')} | {right} | "
              f"{_med(d, 'est_turn_error_deg')} | "
              f"{_med(d, 'est_extent_error_m', 1e3)} | {looks} | {agree} | {why} |")  # fmt: skip
    hidden = [k for k in keys if depth[k].get("unknown") and depth[k]["failure"]
              not in EXCLUDED_LABELS and truth[k]["failure"] not in EXCLUDED_LABELS]  # fmt: skip
    if hidden:
        won = sum(bool(depth[k]["success"]) for k in hidden)
        print(
            f"\nObjects with no model ({b}): {won}/{len(hidden)} ({100 * won / len(hidden):.1f}%)"
        )
    if args.noise is not None:
        runs = sorted(args.noise.glob("*_*mm"))
        print("\nSuccess (slip) against depth noise at 1 m and segmenter, the same scenes:\n")
        print("| segmentation | noise mm | " + " | ".join(OBJECT_KINDS) + " | centre mm (all) |")
        print("|---|---|" + "---|" * len(OBJECT_KINDS) + "---|")
        for run in sorted(
            runs, key=lambda q: (q.name.split("_")[0], float(q.name.split("_")[1][:-2]))
        ):
            m = re.fullmatch(r"(\w+)_([\d.]+)mm", run.name)
            if m is None or not (run / "trials.jsonl").exists():
                continue
            rows = [
                r for r in read_rows(run / "trials.jsonl") if r["failure"] not in EXCLUDED_LABELS
            ]
            cells = []
            for kind in OBJECT_KINDS:
                sel = [r for r in rows if r["object"] == kind]
                k = sum(bool(r["success"]) for r in sel)
                cells.append(f"{k}/{len(sel)} ({100 * k / len(sel):.0f}%)" if sel else "-")
            print(f"| {m.group(1)} | {m.group(2)} | " + " | ".join(cells)
                  + f" | {_med(rows, 'est_center_error_m', 1e3)} |")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
