"""Why the rigid grasp model fails: every grasp of its family, and what stopped each one.

A rigid object whose pivot planning fails (``ik`` or ``plan``) has considered every grasp of the
rigid family (``reorient.planning.pivot.rigid_grasp_family``: pitches about the closing axis, two
grasp heights where the object allows, both closing directions) on every admissible edge:
``plan_pivot`` raises only then, and the row's ``detail`` holds one entry per grasp of that last
attempt. (A ``plan`` failure of the approach, RRTConnect to the pregrasp, comes after a pivot plan
was found; its detail has no grasp entries, and it is counted apart.) This script reads a study's
rows and prints, per object class, the failures of each kind, the grasps of the last attempt, and
what stopped them. Since the batched planner (``reorient.planning.path_ik``) a grasp is infeasible
when the analytic IK grid (36 values of q7, the eight arm branches, every waypoint of the descent
and the pivot) holds no path for it: its pregrasp or a pivot waypoint has no solution within the
joint limits (``grasp pose out of reach`` from the batched screen, ``grid: no solution``), or no
chain of solutions connects within the joint-jump limit (``grid: no connection``); else its path
collides, or its descent or retreat fails. Older rows (the warm-started local solver) name a joint
limit along the path, an IK residual or a joint jump instead. A failure all of whose grasps are
grid-infeasible is shown infeasible for the whole family (the count is printed).

With ``--each``, one line per failure follows the table: its scene and object, attempts, grasps
tried and how many of its last attempt's grasps each cause stopped, and the median over its
grasps of the first waypoint that no grid path reaches.

Usage::

    .venv/bin/python scripts/rigid_failures.py data/results/study
    .venv/bin/python scripts/rigid_failures.py data/results/study --each
"""

from __future__ import annotations

import argparse
import re
from collections import Counter
from pathlib import Path

from reorient.evaluation.runner import read_rows

#: What stopped one grasp, from its entry in a row's detail (first match wins).
CAUSES = (
    ("grasp pose out of reach", r"grasp pose unreachable"),
    ("grid: no solution", r"no solution within the joint limits at waypoint"),
    ("grid: no connection", r"no \(q7, branch\) node at waypoint"),
    ("path: joint limit", r"pivot path: ik: joint limit"),
    ("path: IK residual", r"pivot path: ik: waypoint \d+ residual"),
    ("path: joint jump", r"pivot path: ik: joint jump"),
    ("descent or retreat", r"descent:|retreat"),
    ("collision", r"collides"),
)
#: Causes that the analytic IK grid shows infeasible: no (q7, branch) path exists for the grasp
#: (its pregrasp or a pivot waypoint has no solution within the limits, or no path connects).
INFEASIBLE = ("grasp pose out of reach", "grid: no solution", "grid: no connection")


def cause(entry: str) -> str:
    """The cause of one grasp's failure (one of ``CAUSES``, else ``"other"``)."""
    return next((name for name, pattern in CAUSES if re.search(pattern, entry)), "other")


def main() -> int:
    p = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    p.add_argument("folder", type=Path, help="a study's folder (holding trials.jsonl)")
    p.add_argument("--each", action="store_true", help="also one line per failure")
    args = p.parse_args()
    rows = [
        r
        for r in read_rows(args.folder / "trials.jsonl")
        if r["mode"] == "rigid" and r["failure"] in ("ik", "plan")
    ]
    kinds = sorted({r["object"] for r in rows})
    print(f"rigid planning failures in {args.folder}: {len(rows)}")
    head = ["class", "failures", "approach only", "grasps per failure (median)"]
    head += [name for name, _ in CAUSES] + ["other"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for kind in kinds:
        mine = [r for r in rows if r["object"] == kind]
        counts: Counter[str] = Counter()
        approach, per = 0, []
        for r in mine:
            entries = _entries(r)
            counts.update(cause(e) for e in entries)
            if entries:
                per.append(len(entries))
            else:
                approach += 1
        total = max(1, sum(counts.values()))
        share = [f"{100 * counts[n] / total:.0f}%" for n, _ in CAUSES] + [
            f"{100 * counts['other'] / total:.0f}%"
        ]
        median = sorted(per)[len(per) // 2] if per else "-"
        print(f"| {kind} | {len(mine)} | {approach} | {median} | " + " | ".join(share) + " |")
    shown = [r for r in rows if _entries(r) and all(cause(e) in INFEASIBLE for e in _entries(r))]
    print(
        f"\nshown infeasible over the whole (q7, branch) grid for every grasp of the family: "
        f"{len(shown)} of {len(rows)} (the rest: a grasp's path collides, the approach, or an "
        "older row's local solver)"
    )
    if args.each:
        print("\nscene/object  class     attempts  grasps  causes of the last attempt's grasps; "
              "first waypoint no grid path reaches (median over its grasps)")  # fmt: skip
        for r in sorted(rows, key=lambda r: (r["scene"], r["object_index"])):
            entries = _entries(r)
            counts = Counter(cause(e) for e in entries)
            what = ", ".join(f"{n} {k}" for k, n in counts.most_common())
            where = f"{r['scene']}/{r['object_index']}"
            first = [
                int(m)
                for e in entries
                for m in re.findall(r"\((?:pivot|descent) waypoint (\d+)\)", e)
            ]
            at = f"; waypoint {sorted(first)[len(first) // 2]}" if first else ""
            print(f"{where:13} {r['object']:9} {r['attempts']:8} {r['grasps_tried']:7}  {what}{at}")
    return 0


def _entries(row: dict) -> list[str]:
    """One entry per grasp of the row's last attempt (its detail, split)."""
    return [e for e in row["detail"].split("; ") if e.startswith("edge ")]


if __name__ == "__main__":
    raise SystemExit(main())
