"""Success-rate evaluation over seeded random scenes, resumable, optionally in parallel.

Scene ``i`` of a run with seed ``S`` is drawn from ``(S, i)`` alone
(:func:`reorient.sim.sampling.scene_rng`), so it is the same whatever ``trials`` and ``workers``
are. Each finished scene is appended to ``DIR/trials.jsonl`` at once (one JSON object per object per
scene); a rerun with the same arguments skips the scenes already there, so a killed run resumes
without repeating or losing a finished scene. ``DIR/summary.json`` is rewritten from all rows at the
end.
"""

from __future__ import annotations

import json
import multiprocessing as mp
import sys
import time
from collections.abc import Iterator, Sequence
from functools import cache
from pathlib import Path
from typing import Any

from tqdm import tqdm

from reorient.evaluation.stats import summarize
from reorient.geometry.objects import OBJECT_KINDS
from reorient.planning.ik import PandaIK
from reorient.planning.pivot import PIVOT_MODES
from reorient.rollout.episode import run_scene
from reorient.rollout.rows import TrialRow, trial_row
from reorient.sim.sampling import PlacedObject, sample_scene, scene_rng
from reorient.sim.scene_file import file_digest, load_scene_file


@cache
def _ik() -> PandaIK:
    """One IK solver per process (building it compiles the robot model)."""
    return PandaIK()


def run_one_scene(
    mode: str,
    objects: Sequence[str],
    seed: int,
    index: int,
    placed: Sequence[PlacedObject] | None = None,
) -> list[TrialRow]:
    """Run scene ``index`` of a run with ``seed`` and return its rows (one per object).

    Args:
        mode: Grasp model.
        objects: Object kinds of a random scene (ignored when ``placed`` is given).
        seed: Run seed: draws the random scene with ``index`` and seeds the approach planner.
        index: Scene index.
        placed: An explicit scene (from a scene file) instead of the random one.
    """
    t0 = time.perf_counter()
    if placed is None:
        placed = sample_scene(objects, scene_rng(seed, index))
    result = run_scene(placed, mode=mode, ik=_ik(), seed=seed * 100_003 + index)
    wall = time.perf_counter() - t0
    return [trial_row(obj, index, seed, wall) for obj in result.objects]


def _star(args: tuple) -> list[TrialRow]:
    return run_one_scene(*args)


def _drop_partial_line(path: Path) -> None:
    """Cut a last line that a killed run left without its newline, so appends start clean."""
    if not path.exists() or path.stat().st_size == 0:
        return
    data = path.read_bytes()
    if not data.endswith(b"\n"):
        path.write_bytes(data[: data.rfind(b"\n") + 1])


def read_rows(path: Path) -> list[TrialRow]:
    """Rows of a ``trials.jsonl`` file; a truncated last line (a killed run) is ignored."""
    rows = []
    if path.exists():
        for line in path.read_text().splitlines():
            try:
                rows.append(json.loads(line))
            except json.JSONDecodeError:
                continue
    return rows


def select_rows(
    rows: Sequence[TrialRow], seed: int, trials: int, modes: Sequence[str]
) -> list[TrialRow]:
    """The rows of a run with ``seed``: scenes below ``trials``, grasp models in ``modes``."""
    return [r for r in rows if r.get("seed") == seed and r["scene"] < trials and r["mode"] in modes]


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
) -> dict[str, Any]:
    """Run ``trials`` scenes per mode and write ``trials.jsonl`` and ``summary.json`` in ``out``.

    Args:
        modes: Grasp models to run, each on the same scenes.
        objects: Object kinds, one of each per random scene (None with ``scene_file``).
        trials: Number of scenes (with ``scene_file``: the first ``trials`` of the file, None for
            all of them).
        seed: Run seed; random scene ``i`` is drawn from ``(seed, i)``; also seeds the planner.
        out: Output folder. It also gets ``run.json`` (the arguments that define the scenes, so
            that a resume cannot mix two runs). Figures are drawn separately
            (:func:`reorient.viz.evaluation.write_plots`; the CLI does it after a run).
        workers: Parallel processes (1: in this process).
        progress: Show a progress bar (rate and time left) on stderr.
        scene_file: Run the explicit scenes of this JSON file (:mod:`reorient.sim.scene_file`)
            instead of random ones.

    Returns:
        The summary (also written to ``out/summary.json``).

    Raises:
        ValueError: For an unknown mode or object kind, a bad count, a malformed scene file
            (:class:`reorient.sim.scene_file.SceneFileError`), or an output folder that holds a
            different run.
    """
    bad = [m for m in modes if m not in PIVOT_MODES]
    if bad or not modes:
        raise ValueError(f"Unknown mode(s) {bad or modes}; valid modes: {PIVOT_MODES}")
    explicit: list[list[PlacedObject]] | None = None
    if scene_file is not None:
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
        bar = tqdm(
            total=trials * len(modes), initial=trials * len(modes) - len(jobs), unit="scene",
            file=sys.stderr, desc="evaluate", smoothing=0.1,
        )  # fmt: skip
    with path.open("a") as fh:
        if workers == 1:
            results: Iterator = map(_star, jobs)
            pool = None
        else:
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
    mine = select_rows(rows, seed, trials, modes)
    summary = summarize(mine, time.perf_counter() - t0)
    summary["run"] = run
    (folder / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    return summary
