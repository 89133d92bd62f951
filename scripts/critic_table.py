"""The critic side by side: the same scenes planned without and with ``--critic``
(:func:`reorient.evaluation.critic_report.side_by_side`).

For each pair of folders (``BASE=WITH``: a run's scenes without and with the critic), per grasp
model and object class over the objects tried in both: success, the candidates whose path was
solved per object (``grasps_tried``, the planner's work; median and mean), the planning wall
time per object (``plan_s``, median), the position error of the objects moved (median), and the
objects that stood up only without (lost) or only with the critic (won).

Usage::

    .venv/bin/python scripts/critic_table.py \\
        data/results/randomized=data/results/critic/randomized \\
        data/results/crowded/four=data/results/critic/crowded/four
"""

from __future__ import annotations

import argparse
from pathlib import Path

from reorient.evaluation.critic_report import format_side_by_side, side_by_side


def main() -> int:
    p = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    p.add_argument("pairs", nargs="+", metavar="BASE=WITH", help="folders without and with")
    p.add_argument(
        "--no-times", action="store_true",
        help="leave out the planning time (runs made at other times, on a machine otherwise busy)",
    )  # fmt: skip
    args = p.parse_args()
    for k, pair in enumerate(args.pairs):
        base, sep, with_critic = pair.partition("=")
        if not sep:
            p.error(f"expected BASE=WITH, two folders joined by '=', got {pair!r}")
        rows = side_by_side(base, with_critic)
        print(format_side_by_side(Path(base).name, rows, header=k == 0, times=not args.no_times))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
