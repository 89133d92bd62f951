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
from reorient.sampling import PlacedObject, sample_scene, scene_rng

TRIAL_KEYS = (
    "object", "mode", "scene", "seed", "success", "failure", "tilt_deg", "position_error_m",
    "yaw_error_deg", "seed_score", "plan_s", "sim_s", "wall_s",
)  # fmt: skip

#: The targets of the full study (issue 5) for the slip grasp model, per object class: binary
#: success rate, the lower end of its 95% interval, and the median final errors.
TARGETS = {
    "success_rate": 0.98,
    "ci95_low": 0.96,
    "tilt_deg_median": 1.0,
    "position_error_m_median": 0.005,
    "yaw_error_deg_median": 3.0,
}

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


def run_one_scene(
    mode: str,
    objects: Sequence[str],
    seed: int,
    index: int,
    placed: Sequence[PlacedObject] | None = None,
) -> list[dict[str, Any]]:
    """Run scene ``index`` of a run with ``seed`` and return its rows (one per object).

    Args:
        mode: Grasp model.
        objects: Object kinds of a random scene (ignored when ``placed`` is given).
        seed: Run seed: draws the random scene with ``index`` and seeds the approach planner.
        index: Scene index.
        placed: An explicit scene (from a scene file) instead of the random one.
    """
    global _IK
    from reorient.ik import PandaIK
    from reorient.trial import run_scene

    if _IK is None:
        _IK = PandaIK()
    t0 = time.perf_counter()
    if placed is None:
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


def _star(args: tuple) -> list[dict[str, Any]]:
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


def _check_run(folder: Path, run: dict[str, Any]) -> None:
    """Refuse to mix two different runs in one folder; record this run's arguments otherwise."""
    path = folder / "run.json"
    if path.exists():
        old = json.loads(path.read_text())
        diff = sorted(k for k in run if old.get(k) != run[k])
        if diff:
            raise ValueError(
                f"{folder} holds results of a different run ({', '.join(diff)} differ: "
                f"{ {k: old.get(k) for k in diff} } there, { {k: run[k] for k in diff} } now); "
                "choose another output folder or delete that one"
            )
    else:
        path.write_text(json.dumps(run, indent=2) + "\n")


def evaluate(
    modes: Sequence[str],
    objects: Sequence[str] | None,
    trials: int | None,
    seed: int,
    out: str | Path,
    workers: int = 1,
    progress: bool = True,
    scene_file: str | Path | None = None,
    plots: bool = True,
) -> dict[str, Any]:
    """Run ``trials`` scenes per mode and write ``trials.jsonl`` and ``summary.json`` in ``out``.

    Args:
        modes: Grasp models to run, each on the same scenes.
        objects: Object kinds, one of each per random scene (None with ``scene_file``).
        trials: Number of scenes (with ``scene_file``: the first ``trials`` of the file, None for
            all of them).
        seed: Run seed; random scene ``i`` is drawn from ``(seed, i)``; also seeds the planner.
        out: Output folder. It also gets ``run.json`` (the arguments that define the scenes, so
            that a resume cannot mix two runs) and, with ``plots``, ``plots/*.png``.
        workers: Parallel processes (1: in this process).
        progress: Show a progress bar (rate and time left) on stderr.
        scene_file: Run the explicit scenes of this JSON file (:mod:`reorient.scene_file`)
            instead of random ones.
        plots: Write the evaluation's figures (:func:`reorient.plotting_eval.write_plots`).

    Returns:
        The summary (also written to ``out/summary.json``).

    Raises:
        ValueError: For an unknown mode or object kind, a bad count, a malformed scene file
            (:class:`reorient.scene_file.SceneFileError`), or an output folder that holds a
            different run.
    """
    bad = [m for m in modes if m not in PIVOT_MODES]
    if bad or not modes:
        raise ValueError(f"Unknown mode(s) {bad or modes}; valid modes: {PIVOT_MODES}")
    explicit: list[list[PlacedObject]] | None = None
    if scene_file is not None:
        from reorient.scene_file import file_digest, load_scene_file

        if objects:
            raise ValueError("give either object kinds (random scenes) or a scene file, not both")
        explicit = load_scene_file(scene_file)
        if trials is not None and not 1 <= trials <= len(explicit):
            raise ValueError(
                f"trials must be in [1, {len(explicit)}] for {scene_file}, got {trials}"
            )
        trials = len(explicit) if trials is None else trials
        run: dict[str, Any] = {"seed": seed, "objects": None, "scene_file": Path(scene_file).name,
               "scene_file_sha256": file_digest(scene_file)}  # fmt: skip
    else:
        bad = [k for k in objects or () if k not in OBJECT_KINDS]
        if bad or not objects:
            raise ValueError(
                f"Unknown object kind(s) {bad or objects}; valid kinds: {OBJECT_KINDS}"
            )
        if trials is None or trials < 1:
            raise ValueError(f"trials must be at least 1, got {trials}")
        run = {"seed": seed, "objects": list(objects), "scene_file": None,
               "scene_file_sha256": None}  # fmt: skip
    if workers < 1:
        raise ValueError(f"workers must be at least 1, got {workers}")
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    _check_run(folder, run)
    path = folder / "trials.jsonl"
    _drop_partial_line(path)
    rows = read_rows(path)
    done = {(r["mode"], r["scene"]) for r in rows if r.get("seed") == seed}
    kinds = tuple(objects or ())
    jobs = [
        (m, kinds, seed, i, None if explicit is None else explicit[i])
        for m, i in _pending(done, modes, trials)
    ]
    t0 = time.perf_counter()
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(
            total=trials * len(modes), initial=trials * len(modes) - len(jobs), unit="scene",
            file=sys.stderr, desc="evaluate", smoothing=0.1,
        )  # fmt: skip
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
    summary["run"] = run
    (folder / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    if plots:
        from reorient.plotting_eval import write_plots

        write_plots(mine, summary, folder / "plots")
    return summary


def format_summary(summary: dict[str, Any], markdown: bool = False) -> str:
    """A table of a summary: one row per mode and object class.

    Columns: trials, successes and rate with its Wilson 95% interval, the study's score (mean),
    median tilt [deg], position error [mm] and yaw error [deg] over all trials, failure counts.

    Args:
        summary: As returned by :func:`summarize` or :func:`evaluate`.
        markdown: A Markdown table (for the README) instead of aligned plain text.
    """
    head = ["mode", "object", "trials", "success", "95% CI", "score", "tilt deg", "pos mm",
            "yaw deg", "failures"]  # fmt: skip
    body = []
    for mode in [m for m in PIVOT_MODES if m in summary]:
        for kind, s in summary[mode].items():
            lo, hi = s["ci95"]
            fails = ", ".join(f"{k} {v}" for k, v in sorted(s["failures"].items()))

            def num(key: str, scale: float = 1.0, digits: int = 2, s: dict = s) -> str:
                v = s.get(key)
                return "-" if v is None else f"{scale * v:.{digits}f}"

            body.append([
                mode, kind, str(s["trials"]),
                f"{s['successes']} ({100 * s['success_rate']:.1f}%)",
                f"[{100 * lo:.1f}, {100 * hi:.1f}]", num("seed_score_mean", digits=1),
                num("tilt_deg_median"), num("position_error_m_median", 1e3, 1),
                num("yaw_error_deg_median"), fails or "-",
            ])  # fmt: skip
    if markdown:
        lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        return "\n".join(lines + ["| " + " | ".join(r) + " |" for r in body])
    widths = [max(len(r[i]) for r in [head, *body]) for i in range(len(head))]
    left = {0, 1, len(head) - 1}
    return "\n".join(
        "  ".join(c.ljust(w) if i in left else c.rjust(w) for i, (c, w) in
                  enumerate(zip(r, widths, strict=True))).rstrip()
        for r in [head, *body]
    )  # fmt: skip


def check_targets(summary: dict[str, Any], mode: str = "slip") -> list[dict[str, Any]]:
    """Each of ``TARGETS`` for each object class of ``mode``: the measured value and whether it
    meets the target (rates: at least the target; errors: at most the target).

    Returns:
        Rows ``{object, target, limit, measured, met}``.

    Raises:
        ValueError: If the summary holds no results for ``mode``.
    """
    if mode not in summary:
        modes = [m for m in PIVOT_MODES if m in summary]
        raise ValueError(f"the summary holds no {mode!r} results; it holds {modes}")
    out = []
    for kind, s in summary[mode].items():
        for key, limit in TARGETS.items():
            value = s["ci95"][0] if key == "ci95_low" else s.get(key)
            at_least = key in ("success_rate", "ci95_low")
            met = value is not None and (value >= limit if at_least else value <= limit)
            out.append({"object": kind, "target": key, "limit": limit, "measured": value,
                        "met": bool(met)})  # fmt: skip
    return out


def format_targets(summary: dict[str, Any], mode: str = "slip") -> str:
    """:func:`check_targets` as a text table, with the margin of every missed target."""
    lines = [f"{'object':9} {'target':24} {'limit':>8} {'measured':>9}  verdict"]
    for t in check_targets(summary, mode):
        scale, unit = (1e3, " mm") if t["target"].startswith("position") else (1.0, "")
        v = t["measured"]
        shown = "-" if v is None else f"{scale * v:.4g}{unit}"
        verdict = "met" if t["met"] else "MISSED"
        if not t["met"] and v is not None:
            verdict += f" by {scale * abs(v - t['limit']):.3g}{unit}"
        lines.append(
            f"{t['object']:9} {t['target']:24} {scale * t['limit']:>8.4g} {shown:>9}  {verdict}"
        )
    return "\n".join(lines)


__all__ = ["FAILURE_REASONS", "TARGETS", "TRIAL_KEYS", "check_targets", "evaluate",
           "format_summary", "format_targets", "read_rows", "summarize",
           "wilson_interval"]  # fmt: skip
