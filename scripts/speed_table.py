"""The README's speed table: the benchmark's headline numbers side by side.

Reads ``data/results/benchmark.json`` (``before``: main before the batched planning, measured from
a git worktree; ``after``: this code, its default grid search, rewritten by ``make studies``) and
``data/results/benchmark_local.json`` (this code with ``--path-search local``, the planner before
the grid search), each written by ``scripts/benchmark.py --json``, and prints one Markdown table,
a column per run. A number a run did not measure is ``-``.

Usage::

    .venv/bin/python scripts/speed_table.py                 # the committed files
    .venv/bin/python scripts/speed_table.py --root runs/results
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1] / "data" / "results"


def _get(run: dict[str, Any], *keys: str) -> float | None:
    value: Any = run
    for key in keys:
        if not isinstance(value, dict) or key not in value:
            return None
        value = value[key]
    return float(value)


def _pair(run: dict[str, Any], key: str, fmt: str, unit: str = "") -> str:
    a, b = _get(run, key, "rigid"), _get(run, key, "slip")
    if a is None or b is None:
        return "-"
    return f"{a:{fmt}} / {b:{fmt}}{unit}"


def _rates(run: dict[str, Any]) -> str:
    vals = [_get(run, "trials_per_min", "1"), _get(run, "trials_per_min", "2"),
            _get(run, "trials_per_min_ray", "2")]  # fmt: skip
    return " / ".join("-" if v is None else f"{v:.0f}" for v in vals)


def table(columns: Sequence[tuple[str, dict[str, Any]]]) -> str:
    """The Markdown table of ``columns`` (heading, the run's JSON)."""
    rows = [
        ("pivot planning per object, rigid / slip",
         lambda r: _pair(r, "plan_pivot_s_per_object", ".2f", " s")),
        ("scene wall time / its physics time, rigid / slip",
         lambda r: _pair(r, "wall_over_mj_step", ".2f")),
        ("median robot time per object moved, rigid / slip",
         lambda r: _pair(r, "cycle_s_median", ".2f", " s")),
        ("trials per minute, 1 worker / 2 workers / Ray (2)", _rates),
    ]  # fmt: skip
    head = "| | " + " | ".join(name for name, _ in columns) + " |"
    lines = [head, "|---" * (len(columns) + 1) + "|"]
    for label, cell in rows:
        lines.append(f"| {label} | " + " | ".join(cell(run) for _, run in columns) + " |")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--root", type=Path, default=ROOT, help="where the benchmark files are")
    args = p.parse_args(argv)
    bench = json.loads((args.root / "benchmark.json").read_text())
    local = json.loads((args.root / "benchmark_local.json").read_text())
    manifest = args.root / "benchmark_local.manifest.json"
    if "machine" not in local and manifest.exists():  # written without --json-key: its manifest
        local["machine"] = json.loads(manifest.read_text()).get("cpu", {}).get("model", "?")
    before = bench.get("before", {})
    columns = [
        (f"before ({before.get('commit', '?')})", before),
        ("now, local search", local),
        ("now, grid search (default)", bench.get("after", {})),
    ]
    print(table(columns))
    machines = {name: run.get("machine", "?") for name, run in columns}
    if len(set(machines.values())) == 1:
        print(f"\n(every column measured on {next(iter(machines.values()))})")
    else:  # not comparable: say which machine each column ran on
        print("\n(" + "; ".join(f"{n}: {m}" for n, m in machines.items()) + ")")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
