"""The crowded study's tables, from its committed rows (``scripts/crowded_study.sh``).

Three tables, both grasp models:

- per object class over the study's two sets (four and five objects per scene, 5 mm apart at
  least): success with its 95% Wilson interval and the failure labels;
- success against the gap to the nearest neighbour as the scene starts (``initial_gap_m``), in
  10 mm bins;
- the pushes: objects whose grasp a push freed (``pushes``), how many of them stood up, their
  share of all successes, and any object a push knocked over or off the table (a ``push``
  failure, or ``disturbed_by`` naming a push);
- per set (subfolder) and grasp model: success over every class, and the pushes.

Usage::

    .venv/bin/python scripts/crowded_table.py data/results/crowded
    .venv/bin/python scripts/crowded_table.py runs/pairs   # a folder of crowded_pairs.py runs
"""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path

from reorient.evaluation.runner import read_rows
from reorient.evaluation.stats import rate_text, wilson_interval
from reorient.geometry.objects import ALL_KINDS
from reorient.rollout.judge import EXCLUDED_LABELS

#: Upper ends of the gap bins [m] (the last open).
GAP_BINS = (0.01, 0.02, 0.03, float("inf"))


def _rate(rows: list[dict]) -> str:
    return rate_text(sum(bool(r["success"]) for r in rows), len(rows)) if rows else "-"


#: Their labels.
GAP_LABELS = ("0-10 mm", "10-20 mm", "20-30 mm", ">= 30 mm")


def _bin(gap: float) -> str:
    return next(label for hi, label in zip(GAP_BINS, GAP_LABELS, strict=True) if gap < hi)


def main() -> int:
    p = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    p.add_argument("folder", type=Path, help="the study's folder (one subfolder per set)")
    args = p.parse_args()
    sets = {f.parent.name: read_rows(f) for f in sorted(args.folder.glob("*/trials.jsonl"))}
    rows = [r for rs in sets.values() for r in rs if r["failure"] not in EXCLUDED_LABELS]
    modes = sorted({r["mode"] for r in rows}, reverse=True)  # slip first
    print(f"sets: {', '.join(f'{k} ({len(v)} rows)' for k, v in sets.items())}\n")
    print("| mode | object | success | Wilson low | failures |")
    print("|---|---|---|---|---|")
    for mode in modes:
        for kind in [k for k in ALL_KINDS if any(r["object"] == k for r in rows)]:
            mine = [r for r in rows if r["mode"] == mode and r["object"] == kind]
            ok = sum(bool(r["success"]) for r in mine)
            fails = Counter(r["failure"] for r in mine if not r["success"])
            low = 100 * wilson_interval(ok, len(mine))[0]
            labels = ", ".join(f"{k} {n}" for k, n in sorted(fails.items())) or "-"
            print(f"| {mode} | {kind} | {_rate(mine)} | {low:.1f}% | {labels} |")
    print("\n| mode | gap " + " | ".join(GAP_LABELS) + " |")
    print("|---|" + "---|" * len(GAP_LABELS))
    for mode in modes:
        mine = [r for r in rows if r["mode"] == mode and r["initial_gap_m"] is not None]
        cells = [_rate([r for r in mine if _bin(r["initial_gap_m"]) == b]) for b in GAP_LABELS]
        print(f"| {mode} | " + " | ".join(cells) + " |")
    print("\n| mode | objects pushed | of them stood up | share of successes | knocked by a push |")
    print("|---|---|---|---|---|")
    for mode in modes:
        mine = [r for r in rows if r["mode"] == mode]
        pushed = [r for r in mine if r.get("pushes")]
        ok = sum(bool(r["success"]) for r in mine)
        freed = sum(bool(r["success"]) for r in pushed)
        knocked = sum(r["failure"] == "push" or r.get("disturbed_by") is not None for r in mine)
        print(f"| {mode} | {len(pushed)} | {freed} | {freed} of {ok} | {knocked} |")
    print("\n| set | " + " | ".join(modes) + " |")
    print("|---|" + "---|" * len(modes))
    for name, set_rows in sets.items():
        cells, tried = [], [r for r in set_rows if r["failure"] not in EXCLUDED_LABELS]
        for mode in modes:
            mine = [r for r in tried if r["mode"] == mode]
            ok = sum(bool(r["success"]) for r in mine)
            pushes = sum(bool(r.get("pushes")) for r in mine)
            cells.append(f"{ok}/{len(mine)} ({pushes} pushed)")
        print(f"| {name} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
