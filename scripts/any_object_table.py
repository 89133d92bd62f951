"""The README's any-object table, from the committed study (``scripts/any_object_study.sh``).

Per object kind and grasp model: the resting-probability mass from which no graspable pivots
lead upright (from its pivot graph: the gripper's limit, the same in every run; ``-`` for the
cuboid and cylinder, whose graphs change with the size drawn for each scene), the objects drawn
upright or unreachable (not tried, left out of the success rate), the success rate over the
rest with its 95% Wilson interval, the same over the objects whose plan had two or more pivots,
and the median robot time per object moved.

Usage::

    .venv/bin/python scripts/any_object_table.py data/results/any_object
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from reorient.evaluation.runner import read_rows
from reorient.evaluation.stats import rate_text
from reorient.geometry.mesh_object import ycb_object
from reorient.geometry.objects import ALL_KINDS, MESH_KINDS
from reorient.rollout.judge import EXCLUDED_LABELS


def _rate(rows: list[dict]) -> str:
    return rate_text(sum(bool(r["success"]) for r in rows), len(rows))


def main() -> int:
    p = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    p.add_argument("folder", type=Path, help="the study's folder (one subfolder per object set)")
    args = p.parse_args()
    rows = [r for f in sorted(args.folder.glob("*/trials.jsonl")) for r in read_rows(f)]
    modes = sorted({r["mode"] for r in rows}, reverse=True)  # slip first
    print("| object | unreachable mass | mode | upright / unreachable drawn | success | "
          "two or more pivots | cycle s |")  # fmt: skip
    print("|---|---|---|---|---|---|---|")
    for kind in [k for k in ALL_KINDS if any(r["object"] == k for r in rows)]:
        # A primitive's graph depends on its size, drawn per scene: no one mass to print.
        mass = f"{ycb_object(kind).graph.unreachable_mass():.2f}" if kind in MESH_KINDS else "-"
        for mode in modes:
            mine = [r for r in rows if r["object"] == kind and r["mode"] == mode]
            tried = [r for r in mine if r["failure"] not in EXCLUDED_LABELS]
            multi = [r for r in tried if (r.get("planned_pivots") or 0) >= 2]
            up = sum(r["failure"] == "already_upright" for r in mine)
            out = sum(r["failure"] == "unreachable" for r in mine)
            cycles = [r["cycle_s"] for r in tried if r.get("cycle_s") is not None]
            cycle = f"{np.median(cycles):.1f}" if cycles else "-"
            print(f"| {kind} | {mass} | {mode} | {up} / {out} of {len(mine)} | "
                  f"{_rate(tried)} | {_rate(multi)} | {cycle} |")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
