"""Success-rate evaluation over seeded random scenes, resumable, optionally in parallel.

Scene ``i`` of a run with seed ``S`` is drawn from ``(S, i)`` alone (:func:`sampling.scene_rng`),
so it is the same whatever ``trials`` and ``workers`` are. Each finished scene is appended to
``DIR/trials.jsonl`` at once (one JSON object per object per scene); a rerun with the same
arguments skips the scenes already there, so a killed run resumes without repeating or losing a
finished scene. ``DIR/summary.json`` is rewritten from all rows at the end.
"""

from __future__ import annotations

import json
import math
import sys
import time
from collections import Counter
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from reorient.metrics import FAILURE_REASONS
from reorient.objects import OBJECT_KINDS
from reorient.pivot import PIVOT_MODES
from reorient.sampling import sample_scene, scene_rng

TRIAL_KEYS = (
    "object", "mode", "scene", "seed", "success", "failure", "tilt_deg", "position_error_m",
    "yaw_error_deg", "seed_score", "plan_s", "sim_s", "wall_s",
)  # fmt: skip

_IK = None  # one IK solver per process (building it compiles the robot model)


def wilson_interval(successes: int, trials: int, z: float = 1.959964) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion (95% by default).

    .. math:: \\frac{\\hat p + \\frac{z^2}{2n} \\pm z \\sqrt{\\frac{\\hat p (1 - \\hat p)}{n}
        + \\frac{z^2}{4n^2}}}{1 + \\frac{z^2}{n}}
    """
    if trials == 0:
        return (0.0, 1.0)
    p = successes / trials
    denom = 1.0 + z * z / trials
    centre = (p + z * z / (2 * trials)) / denom
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / denom
    return (max(0.0, centre - half), min(1.0, centre + half))


def run_one_scene(mode: str, objects: Sequence[str], seed: int, index: int) -> list[dict[str, Any]]:
    """Run scene ``index`` of a run with ``seed`` and return its rows (one per object)."""
    global _IK
    from reorient.ik import PandaIK
    from reorient.trial import run_scene

    if _IK is None:
        _IK = PandaIK()
    t0 = time.perf_counter()
    placed = sample_scene(objects, scene_rng(seed, index))
    result = run_scene(placed, mode=mode, ik=_IK, seed=seed * 100_003 + index)
    rows = []
    for obj in result.objects:
        row = obj.row()
        row.update(scene=index, seed=seed)
        rows.append(row)
    for row in rows:
        row["scene_wall_s"] = round(time.perf_counter() - t0, 4)
    return rows


def _star(args: tuple[str, Sequence[str], int, int]) -> list[dict[str, Any]]:
    return run_one_scene(*args)


def _drop_partial_line(path: Path) -> None:
    """Cut a last line that a killed run left without its newline, so appends start clean."""
    if not path.exists() or path.stat().st_size == 0:
        return
    data = path.read_bytes()
    if not data.endswith(b"\n"):
        path.write_bytes(data[: data.rfind(b"\n") + 1])


def read_rows(path: Path) -> list[dict[str, Any]]:
    """Rows of a ``trials.jsonl`` file; a truncated last line (a killed run) is ignored."""
    rows = []
    if path.exists():
        for line in path.read_text().splitlines():
            try:
                rows.append(json.loads(line))
            except json.JSONDecodeError:
                continue
    return rows


def summarize(rows: Sequence[dict[str, Any]], wall_s: float | None = None) -> dict[str, Any]:
    """``{mode: {object: {trials, successes, success_rate, ci95, ...}}, wall_s, sim_s}``."""
    out: dict[str, Any] = {}
    for mode in sorted({r["mode"] for r in rows}):
        out[mode] = {}
        for kind in [k for k in OBJECT_KINDS if any(r["object"] == k for r in rows)]:
            sel = [r for r in rows if r["mode"] == mode and r["object"] == kind]
            n, k = len(sel), sum(bool(r["success"]) for r in sel)

            def med(key: str, sel: list = sel) -> float | None:
                vals = [r[key] for r in sel if r.get(key) is not None]
                return round(float(np.median(vals)), 6) if vals else None

            lo, hi = wilson_interval(k, n)
            scores = [r["seed_score"] for r in sel if r.get("seed_score") is not None]
            out[mode][kind] = {
                "trials": n,
                "successes": k,
                "success_rate": round(k / n, 4) if n else None,
                "ci95": [round(lo, 4), round(hi, 4)],
                "seed_score_mean": round(float(np.mean(scores)), 3) if scores else None,
                "tilt_deg_median": med("tilt_deg"),
                "position_error_m_median": med("position_error_m"),
                "yaw_error_deg_median": med("yaw_error_deg"),
                "failures": dict(Counter(r["failure"] for r in sel if not r["success"])),
            }
    out["wall_s"] = round(wall_s, 2) if wall_s is not None else None
    out["sim_s"] = round(sum(r["sim_s"] for r in rows), 2)
    out["scenes"] = len({(r["mode"], r["scene"]) for r in rows})
    return out


def _pending(done: set[tuple[str, int]], modes: Sequence[str], trials: int) -> Iterator:
    for index in range(trials):
        for mode in modes:
            if (mode, index) not in done:
                yield mode, index


def evaluate(
    modes: Sequence[str],
    objects: Sequence[str],
    trials: int,
    seed: int,
    out: str | Path,
    workers: int = 1,
    progress: bool = True,
) -> dict[str, Any]:
    """Run ``trials`` scenes per mode and write ``trials.jsonl`` and ``summary.json`` in ``out``.

    Args:
        modes: Grasp models to run, each on the same scenes.
        objects: Object kinds, one of each per scene.
        trials: Number of scenes.
        seed: Run seed; scene ``i`` is drawn from ``(seed, i)``.
        out: Output folder.
        workers: Parallel processes (1: in this process).
        progress: Show a progress bar on stderr.

    Returns:
        The summary (also written to ``out/summary.json``).
    """
    bad = [m for m in modes if m not in PIVOT_MODES]
    if bad:
        raise ValueError(f"Unknown mode(s) {bad}; valid modes: {PIVOT_MODES}")
    bad = [k for k in objects if k not in OBJECT_KINDS]
    if bad or not objects:
        raise ValueError(f"Unknown object kind(s) {bad or objects}; valid kinds: {OBJECT_KINDS}")
    if trials < 1 or workers < 1:
        raise ValueError("trials and workers must be at least 1")
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "trials.jsonl"
    _drop_partial_line(path)
    rows = read_rows(path)
    done = {(r["mode"], r["scene"]) for r in rows if r.get("seed") == seed}
    jobs = [(m, tuple(objects), seed, i) for m, i in _pending(done, modes, trials)]
    t0 = time.perf_counter()
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(jobs), unit="scene", file=sys.stderr, desc="evaluate")
    with path.open("a") as fh:
        if workers == 1:
            results: Iterator = map(_star, jobs)
            pool = None
        else:
            import multiprocessing as mp

            pool = mp.get_context("spawn").Pool(workers)
            results = pool.imap_unordered(_star, jobs)
        try:
            for scene_rows in results:
                for row in scene_rows:
                    fh.write(json.dumps(row) + "\n")
                fh.flush()
                rows.extend(scene_rows)
                if bar is not None:
                    bar.update(1)
        finally:
            if pool is not None:
                pool.terminate()
            if bar is not None:
                bar.close()
    mine = [r for r in rows if r.get("seed") == seed and r["scene"] < trials and r["mode"] in modes]
    summary = summarize(mine, time.perf_counter() - t0)
    (folder / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    return summary


def format_summary(summary: dict[str, Any]) -> str:
    """A plain-text table of a summary: one row per mode and object class."""
    lines = [
        f"{'mode':6} {'object':9} {'trials':>6} {'success':>8} {'95% CI':>15} "
        f"{'score':>6} {'tilt':>6} {'pos mm':>7}  failures"
    ]
    for mode, per in summary.items():
        if not isinstance(per, dict):
            continue
        for kind, s in per.items():
            lo, hi = s["ci95"]
            fails = ", ".join(f"{k} {v}" for k, v in sorted(s["failures"].items()))
            tilt = s["tilt_deg_median"]
            pos = s["position_error_m_median"]
            lines.append(
                f"{mode:6} {kind:9} {s['trials']:6d} {100 * s['success_rate']:7.1f}% "
                f"[{100 * lo:5.1f}, {100 * hi:5.1f}] {s['seed_score_mean']:6.1f} "
                f"{tilt if tilt is None else round(tilt, 2)!s:>6} "
                f"{pos if pos is None else round(1e3 * pos, 1)!s:>7}  {fails or '-'}"
            )
    return "\n".join(lines)


__all__ = ["FAILURE_REASONS", "TRIAL_KEYS", "evaluate", "format_summary", "read_rows",
           "summarize", "wilson_interval"]  # fmt: skip
