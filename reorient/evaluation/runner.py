"""Success-rate evaluation over seeded random scenes, resumable, optionally in parallel.

Scene ``i`` of a run with seed ``S`` is drawn from ``(S, i)`` alone
(:func:`reorient.sim.sampling.scene_rng`), so it is the same whatever ``trials`` and ``workers``
are. Each finished scene is appended to ``DIR/trials.jsonl`` at once (one JSON object per object per
scene); a rerun with the same arguments skips the scenes whose rows are all there and runs the
others again (first removing the rows of a scene that a kill cut short), so a killed run resumes
without repeating or losing a scene. ``DIR/summary.json`` is rewritten from the rows as scenes
finish (at most every ``SUMMARY_EVERY_S``), when a run is interrupted, and at the end; its
``wall_s`` adds up the wall time of all the runs that built the folder (``runs`` of them).
Unreadable lines of ``trials.jsonl`` are warned about (:class:`TrialsFileWarning`), never skipped
silently.

Each scene's physics factors are drawn from ``(S, i)`` too, from the run's randomisation spec
(:mod:`reorient.sim.randomize`; nominal without one), recorded in ``run.json`` and, as drawn, in
every row (``rand_<factor>``). Scenes run in this process, in a local process pool, or as Ray tasks
(``backend="ray"``, :mod:`reorient.evaluation.ray_backend`); this process alone writes the files,
so the rows do not depend on where a scene ran.
"""

from __future__ import annotations

import contextlib
import fcntl
import gzip
import importlib
import inspect
import json
import multiprocessing as mp
import os
import signal
import sys
import time
import warnings
from collections import defaultdict
from collections.abc import Callable, Iterator, Sequence
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from reorient.evaluation.dataset import CANDIDATES_FILE, CandidateRecord, candidate_records
from reorient.evaluation.stats import summarize
from reorient.geometry.objects import ALL_KINDS
from reorient.perception.perceive import PerceptionConfig
from reorient.planning.critic import Critic, load_critic
from reorient.planning.ik import DEFAULT_PATH_SEARCH, PATH_SEARCHES, PandaIK
from reorient.planning.pivot import PIVOT_MODES
from reorient.rollout.episode import run_scene
from reorient.rollout.results import SceneResult
from reorient.rollout.rows import TrialRow, trial_row
from reorient.sim.physics import Physics
from reorient.sim.randomize import Randomization
from reorient.sim.sampling import (
    CLEARANCE,
    INITIAL_POSES,
    UNKNOWN_PREFIX,
    PlacedObject,
    check_scene_args,
    sample_scene,
    scene_rng,
    split_unknown,
)
from reorient.sim.scene_file import file_digest, load_scene_file


@cache
def _ik(path_search: str = DEFAULT_PATH_SEARCH) -> PandaIK:
    """One IK solver per process and path search (building it compiles the robot model)."""
    return PandaIK(path_search=path_search)


@cache
def _critic(path: str | None) -> Critic | None:
    """The critic of ``path`` (None: none), loaded once per process."""
    return None if path is None else load_critic(path)


#: Least time between two rewrites of ``summary.json`` during a run [s]; a rewrite also waits ten
#: times as long as the last one took, so that summarising grows no larger than a tenth of a run.
SUMMARY_EVERY_S = 5.0
#: Where the scenes run: ``local`` (this machine's process pool) or ``ray`` (Ray tasks, on a
#: local Ray instance or a cluster; the optional extra ``pip install -e ".[ray]"``).
BACKENDS = ("local", "ray")


def run_one_scene(
    mode: str,
    objects: Sequence[str],
    seed: int,
    index: int,
    placed: Sequence[PlacedObject] | None = None,
    randomization: Randomization | None = None,
    perception: PerceptionConfig | None = None,
    initial: str = "lying",
    path_search: str = DEFAULT_PATH_SEARCH,
    min_gap: float = CLEARANCE,
    critic: str | None = None,
) -> list[TrialRow]:
    """Run scene ``index`` of a run with ``seed`` and return its rows (one per object).

    Args:
        mode: Grasp model.
        objects: Object kinds of a random scene (ignored when ``placed`` is given).
        seed: Run seed: draws the random scene with ``index`` and seeds the approach planner.
        index: Scene index.
        placed: An explicit scene (from a scene file) instead of the random one.
        randomization: The distributions the scene's physics factors are drawn from, with
            ``(seed, index)`` (:mod:`reorient.sim.randomize`); None: the nominal scene.
        perception: Where the planner's poses come from (None: the simulator's).
        initial: How a random scene's objects lie (:data:`reorient.sim.sampling.INITIAL_POSES`).
        path_search: How the planner searches a grasp's path
            (:data:`reorient.planning.ik.PATH_SEARCHES`).
        min_gap: Least gap between a random scene's objects [m] (:func:`sample_scene`).
        critic: A critic file (``python -m reorient train``) that orders each plan's
            candidates (:mod:`reorient.planning.critic`), or None.
    """
    result, physics, wall = _scene(
        mode, objects, seed, index, placed, randomization, perception, initial, path_search,
        min_gap, critic,
    )  # fmt: skip
    return [trial_row(obj, index, seed, wall, physics) for obj in result.objects]


def _scene(
    mode: str,
    objects: Sequence[str],
    seed: int,
    index: int,
    placed: Sequence[PlacedObject] | None,
    randomization: Randomization | None,
    perception: PerceptionConfig | None,
    initial: str,
    path_search: str,
    min_gap: float,
    critic: str | None = None,
) -> tuple[SceneResult, Physics, float]:
    """:func:`run_one_scene`'s scene, run: its result, physics factors and wall time [s]."""
    t0 = time.perf_counter()
    spec = randomization or Randomization()
    physics = spec.draw(seed, index)
    if placed is None:
        placed = sample_scene(
            objects,
            scene_rng(seed, index),
            size_scale=physics.size_scale,
            initial=initial,
            min_gap=min_gap,
        )
    result = run_scene(
        placed, mode=mode, ik=_ik(path_search), seed=seed * 100_003 + index, physics=physics,
        pose_noise=spec.pose_noise(physics, seed, index), perception=perception,
        critic=_critic(critic),
    )  # fmt: skip
    return result, physics, time.perf_counter() - t0


def run_one_scene_with_candidates(
    *args: Any, **kwargs: Any
) -> tuple[list[TrialRow], list[CandidateRecord]]:
    """:func:`run_one_scene` (the same arguments), with the scene's learning records
    (:func:`reorient.evaluation.dataset.candidate_records`) beside its rows."""
    bound = inspect.signature(run_one_scene).bind(*args, **kwargs)
    bound.apply_defaults()
    a = bound.arguments
    result, physics, wall = _scene(**a)
    index, seed = a["index"], a["seed"]
    rows = [trial_row(obj, index, seed, wall, physics) for obj in result.objects]
    return rows, candidate_records(result, index, seed, physics)


def _star(args: tuple) -> list[TrialRow]:
    return run_one_scene(*args)


def _star_candidates(args: tuple) -> tuple[list[TrialRow], list[CandidateRecord]]:
    return run_one_scene_with_candidates(*args)


class TrialsFileWarning(UserWarning):
    """Something in an evaluation folder that could not be read, or was skipped or removed: a
    line of ``trials.jsonl`` that is not a JSON row (cut short by a kill), an unfinished scene."""


def _drop_partial_line(path: Path) -> None:
    """Cut a last line that a killed run left without its newline, so appends start clean.

    A last line that is a whole JSON row (only its newline missing) is kept and gets the newline.
    """
    if not path.exists() or path.stat().st_size == 0:
        return
    data = path.read_bytes()
    if data.endswith(b"\n"):
        return
    cut = data.rfind(b"\n") + 1
    if _parse_row(data[cut:]) is not None:
        with path.open("ab") as fh:
            fh.write(b"\n")
    else:
        path.write_bytes(data[:cut])


def _parse_row(line: bytes) -> dict[str, Any] | None:
    """The JSON object on ``line``, or None if it is not one."""
    try:
        row = json.loads(line)
    except (json.JSONDecodeError, UnicodeDecodeError):
        return None
    return row if isinstance(row, dict) else None


def _scan(path: Path) -> tuple[list[tuple[bytes, TrialRow]], list[tuple[int, bytes]]]:
    """The readable rows of ``path`` with their lines, and the unreadable ``(number, line)`` s.

    Blank lines are neither.
    """
    return _scan_lines(path.read_bytes() if path.exists() else b"")


def _scan_lines(data: bytes) -> tuple[list[tuple[bytes, TrialRow]], list[tuple[int, bytes]]]:
    good: list[tuple[bytes, TrialRow]] = []
    bad: list[tuple[int, bytes]] = []
    if data:
        for number, line in enumerate(data.splitlines(), start=1):
            if not line.strip():
                continue
            row = _parse_row(line)
            if row is None:
                bad.append((number, line))
            else:
                good.append((line, row))  # type: ignore[arg-type]
    return good, bad


def _warn_unreadable(path: Path, bad: Sequence[tuple[int, bytes]], stacklevel: int) -> None:
    for number, line in bad:
        warnings.warn(
            f"{path} line {number}: not a JSON row (cut short? {len(line)} characters); skipped",
            TrialsFileWarning,
            stacklevel=stacklevel,
        )


def read_rows(path: Path, *, warn: bool = True) -> list[TrialRow]:
    """Rows of a ``trials.jsonl`` file, in file order.

    A line that is not a JSON object (a line that a killed run cut short) is skipped with an
    :class:`TrialsFileWarning` naming the file and the line number (``warn=False``: silently).
    A missing file has no rows, unless a gzipped copy sits beside it (``trials.jsonl.gz``, as
    committed for the sweeps), which is read instead.
    """
    path = Path(path)
    packed = path.with_name(path.name + ".gz")
    if not path.exists() and packed.exists():
        with gzip.open(packed, "rb") as fh:
            good, bad = _scan_lines(fh.read())
    else:
        good, bad = _scan(path)
    if warn:
        _warn_unreadable(path, bad, stacklevel=3)
    return _unique(path, [row for _, row in good], warn)


def _unique(path: Path, rows: list[TrialRow], warn: bool) -> list[TrialRow]:
    """``rows`` with each (seed, scene, object, grasp model) once, the first kept; repeats (two
    runs appended to one file before folders were locked) are dropped with a
    :class:`TrialsFileWarning` saying how many."""
    seen: set[tuple] = set()
    out = []
    for row in rows:
        key = (row.get("seed"), row.get("scene"), row.get("object_index"), row.get("mode"))
        if key not in seen:
            seen.add(key)
            out.append(row)
    if warn and len(out) < len(rows):
        warnings.warn(
            f"{path}: {len(rows) - len(out)} repeated rows (the same seed, scene, object and "
            "grasp model) dropped, the first of each kept",
            TrialsFileWarning,
            stacklevel=3,
        )
    return out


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


#: The file an evaluation holds locked (``flock``) while it runs in a folder.
LOCK_NAME = ".evaluate.lock"


@contextlib.contextmanager
def folder_lock(folder: Path) -> Iterator[None]:
    """Hold ``folder`` for one run: a second ``evaluate`` into it is refused while this one runs.

    The lock is the operating system's (``fcntl.flock`` on ``LOCK_NAME``), released when the
    process ends however it ends, so a killed run leaves nothing stuck; the file keeps the
    holder's process id for the message.

    Raises:
        ValueError: If another process holds the folder.
    """
    path = Path(folder) / LOCK_NAME
    with path.open("a+") as fh:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            fh.seek(0)
            holder = fh.read().strip() or "?"
            raise ValueError(
                f"{folder} is in use by another evaluate (process {holder}); wait for it to end "
                "or choose another output folder"
            ) from None
        fh.seek(0)
        fh.truncate()
        fh.write(f"{os.getpid()}\n")
        fh.flush()
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def _check_run(folder: Path, run: dict[str, Any]) -> None:
    """Refuse to mix two different runs in one folder; record this run's arguments otherwise."""
    path = folder / "run.json"
    if path.exists():
        old = json.loads(path.read_text())
        old.setdefault("randomize", Randomization().to_json())  # a run from before randomisation
        old.setdefault("path_search", "local")  # a run from before the grid search's default
        # Keys on either side: a key stored only when it is not its default (initial,
        # path_search, perception) must not let a default run into a folder made without it.
        diff = sorted(k for k in set(run) | set(old) if old.get(k) != run.get(k))
        if diff:
            raise ValueError(
                f"{folder} holds results of a different run ({', '.join(diff)} differ: "
                f"{ {k: old.get(k) for k in diff} } there, { {k: run.get(k) for k in diff} } "
                "now; a key missing is its default); choose another output folder or delete "
                "that one"
            )
    else:
        path.write_text(json.dumps(run, indent=2) + "\n")


def _write_atomic(path: Path, data: bytes) -> None:
    """Replace ``path`` by ``data`` so that a kill leaves either the old or the new file."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(data)
    os.replace(tmp, path)


def _resume_rows(
    path: Path, seed: int, modes: Sequence[str], trials: int, sizes: Callable[[int], int | None]
) -> tuple[list[TrialRow], set[tuple[str, int]]]:
    """Read ``trials.jsonl`` for a resume: its rows and the finished ``(mode, scene)`` s.

    A scene is finished when its rows are exactly object indices ``0 .. sizes(scene) - 1``. The
    rows of an unfinished scene of this run (a kill cut its block) are removed from the file, with
    its unreadable lines, so that the scene runs again whole; an unfinished scene outside this run
    (another mode, a later scene) is kept and warned about.
    """
    _drop_partial_line(path)
    good, bad = _scan(path)
    _warn_unreadable(path, bad, stacklevel=4)
    groups: dict[tuple[str, int], list[TrialRow]] = defaultdict(list)
    for _, row in good:
        if row.get("seed") == seed and "mode" in row and "scene" in row:
            groups[(row["mode"], row["scene"])].append(row)
    done: set[tuple[str, int]] = set()
    redo: dict[tuple[str, int], str] = {}
    for (mode, scene), group in groups.items():
        n = sizes(scene)
        indices = sorted(r.get("object_index", -1) for r in group)
        if n is not None and indices == list(range(n)):
            done.add((mode, scene))
            continue
        have = f"rows for object indices {indices} of {n if n is not None else '?'}"
        if mode in modes and scene < trials:
            redo[(mode, scene)] = f"{mode} scene {scene} ({have})"
        else:
            warnings.warn(
                f"{path}: {mode} scene {scene} is incomplete ({have}) and not part of this run; "
                "kept as it is",
                TrialsFileWarning,
                stacklevel=3,
            )
    if redo or bad:
        keep = [(line, r) for line, r in good if (r.get("mode"), r.get("scene")) not in redo]
        _write_atomic(path, b"".join(line + b"\n" for line, _ in keep))
        what = [f"unreadable line(s) {[n for n, _ in bad]}"] if bad else []
        what += [f"the rows of {', '.join(redo.values())}, which run again"] if redo else []
        warnings.warn(f"{path}: removed {' and '.join(what)}", TrialsFileWarning, stacklevel=3)
        good = keep
    return [r for _, r in good], done


def _previous_wall(folder: Path) -> tuple[float, int]:
    """``(wall_s, runs)`` of the runs recorded in ``folder/summary.json``; (0, 0) if none."""
    path = folder / "summary.json"
    if not path.exists():
        return 0.0, 0
    try:
        old = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError):
        warnings.warn(
            f"{path} is not valid JSON; the wall time of the runs before this one is lost",
            TrialsFileWarning,
            stacklevel=3,
        )
        return 0.0, 0
    wall = old.get("wall_s") if isinstance(old, dict) else None
    if not isinstance(wall, (int, float)):
        return 0.0, 0
    runs = old.get("runs", 1)  # a summary from before ``runs`` was kept: one run
    return float(wall), runs if isinstance(runs, int) and runs >= 1 else 1


def evaluate(
    modes: Sequence[str],
    objects: Sequence[str] | None,
    trials: int | None,
    seed: int,
    out: str | Path,
    workers: int = 1,
    progress: bool = True,
    scene_file: str | Path | None = None,
    randomization: Randomization | None = None,
    backend: str = "local",
    address: str | None = None,
    perception: PerceptionConfig | None = None,
    initial: str = "lying",
    path_search: str = DEFAULT_PATH_SEARCH,
    min_gap: float = CLEARANCE,
    candidates: bool = False,
    critic: str | Path | None = None,
) -> dict[str, Any]:
    """Run ``trials`` scenes per mode and write ``trials.jsonl`` and ``summary.json`` in ``out``.

    A rerun with the same arguments into the same folder resumes (:func:`_resume_rows`: only the
    scenes not finished there run, every ``(mode, scene, object_index)`` ends there once);
    ``summary.json`` is rewritten as scenes finish, on an interruption and at the end, its
    ``wall_s`` and ``runs`` counting every run that built the folder (:class:`_Summary`).

    Args:
        modes: Grasp models, each on the same scenes.
        objects: Object kinds, one of each per random scene (None with ``scene_file``).
        trials: Number of scenes (with ``scene_file``: the first ``trials`` of the file, None for
            all of them).
        seed: Run seed; random scene ``i`` is drawn from ``(seed, i)``; also seeds the planner.
        out: Output folder. It also gets ``run.json``, the arguments that define the scenes
            (:func:`_run_record`), so that a resume cannot mix two runs. Figures are drawn
            separately (:func:`reorient.viz.evaluation.write_plots`; the CLI does it after a run).
        workers: Parallel processes (1: this one; Ray: a local instance's CPUs).
        progress: A progress bar on stderr.
        scene_file: Run the explicit scenes of this JSON file (:mod:`reorient.sim.scene_file`).
        randomization: The physics factors' distributions (:mod:`reorient.sim.randomize`).
        backend: ``"local"`` (a process pool) or ``"ray"`` (a Ray task per scene, joining the
            cluster at ``address``, e.g. ``"auto"``, or a local instance): the same rows.
        address: With ``backend="ray"``, the Ray cluster to join (None: a local instance).
        perception: Where the planner's poses come from (None: the simulator's).
        initial: How a random scene's objects lie (:data:`reorient.sim.sampling.INITIAL_POSES`).
        path_search: ``grid`` (default) or ``local`` (:data:`reorient.planning.ik.PATH_SEARCHES`).
        min_gap: Least gap between a random scene's footprints [m] (default 20 mm).
        candidates: Also write ``candidates.jsonl`` (:mod:`reorient.evaluation.dataset`).
        critic: A critic file ordering every plan's candidates (:mod:`reorient.planning.critic`;
            every check still decides), or None: the planner's fixed order.

    Returns:
        The summary (also in ``out/summary.json``): :func:`summarize` of this run's rows, with
        ``wall_s``, ``runs`` and ``run`` (the contents of ``run.json``).

    Raises:
        ValueError: For an unknown mode or kind, a bad count, a malformed scene file, or a
            folder that holds a different run (or is in use).
    """
    randomization = randomization or Randomization()
    run, explicit, trials = _run_record(
        modes, objects, trials, seed, scene_file, randomization, perception, initial, path_search,
        min_gap,
    )  # fmt: skip
    critic = _learning_record(run, candidates, critic)
    _check_backend(workers, backend, address)
    (folder := Path(out)).mkdir(parents=True, exist_ok=True)
    with folder_lock(folder):  # one run at a time per folder
        _check_run(folder, run)
        kinds, path = tuple(objects or ()), folder / "trials.jsonl"
        rows, done = _resume_rows(path, seed, modes, trials, _sizes(kinds, explicit))
        records = _resume_records(folder / CANDIDATES_FILE, done) if candidates else None
        jobs = [
            (m, kinds, seed, i, None if explicit is None else explicit[i], randomization,
             perception, initial, path_search, min_gap, critic)
            for m, i in _pending(done, modes, trials)
        ]  # fmt: skip
        summary = _Summary(folder, rows, run, seed, trials, modes, bool(jobs))
        where = (workers, backend, address)
        _collect(path, jobs, where, summary, progress, trials * len(modes), records)
        return summary.write()


def _learning_record(
    run: dict[str, Any], candidates: bool, critic: str | Path | None
) -> str | None:
    """Add to ``run`` (``run.json``) what a resume must match beside the scenes: ``candidates``
    (records resume only with records) and the critic file's name and digest; returns the
    critic's path as text (None: none).

    Raises:
        ValueError: The critic file is missing or holds no critic (before anything runs).
    """
    run.update({"candidates": True} if candidates else {})
    if critic is None:
        return None
    try:
        load_critic(critic)
    except FileNotFoundError as err:
        raise ValueError(str(err)) from None
    run["critic"] = {"file": Path(critic).name, "sha256": file_digest(critic)}
    return str(critic)


def _resume_records(path: Path, done: set[tuple[str, int]]) -> Path:
    """Keep in ``candidates.jsonl`` the records of the finished ``(mode, scene)`` s only (a kill
    can leave those of a scene whose rows were not all written, or a line cut short); returns
    ``path``."""
    if not path.exists():
        return path
    keep = []
    for line in path.read_bytes().splitlines():
        r = _parse_row(line)
        if r is not None and (r.get("mode"), r.get("scene")) in done:
            keep.append(line + b"\n")
    _write_atomic(path, b"".join(keep))
    return path


def _sizes(
    kinds: Sequence[str], explicit: list[list[PlacedObject]] | None
) -> Callable[[int], int | None]:
    """How many objects (rows) scene ``index`` holds: the random scenes' kinds, or the scene
    file's scene (None past its end)."""

    def size(index: int) -> int | None:
        if explicit is None:
            return len(kinds)
        return len(explicit[index]) if 0 <= index < len(explicit) else None

    return size


def _check_backend(workers: int, backend: str, address: str | None) -> None:
    """Refuse a bad worker count, an unknown backend or an address without Ray."""
    if workers < 1:
        raise ValueError(f"workers must be at least 1, got {workers}")
    if backend not in BACKENDS:
        raise ValueError(f"Unknown backend {backend!r}; valid backends: {BACKENDS}")
    if address is not None and backend != "ray":
        raise ValueError("an address is only for the ray backend (backend='ray')")


def _run_record(
    modes: Sequence[str],
    objects: Sequence[str] | None,
    trials: int | None,
    seed: int,
    scene_file: str | Path | None,
    randomization: Randomization,
    perception: PerceptionConfig | None,
    initial: str,
    path_search: str,
    min_gap: float = CLEARANCE,
) -> tuple[dict[str, Any], list[list[PlacedObject]] | None, int]:
    """The arguments checked and ``run.json``'s record of them: the seed, the object kinds or
    the scene file (its name and digest), ``randomize`` (every factor's distribution),
    ``path_search`` (a folder without it was made with ``local``, the default before the grid
    search), ``initial`` when not ``lying``, ``min_gap`` when not ``CLEARANCE`` and
    ``perception`` with the cameras (as the folders made before each option existed have them);
    returns it with the scene file's scenes (None
    for random ones) and the number of scenes."""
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
        if any(p.unknown for scene in explicit for p in scene) and (
            perception is None or not perception.uses_cameras
        ):
            raise ValueError(
                f'{scene_file} has objects with no model ("unknown": true), planned from what '
                "the cameras see: they need --perception depth"
            )
        run: dict[str, Any] = {"seed": seed, "objects": None, "scene_file": Path(scene_file).name,
               "scene_file_sha256": file_digest(scene_file)}  # fmt: skip
    else:
        bad = [k for k in objects or () if split_unknown(k)[0] not in ALL_KINDS]
        if bad or not objects:
            raise ValueError(
                f"Unknown object kind(s) {bad or objects}; valid kinds: {ALL_KINDS}, each also as "
                f"{UNKNOWN_PREFIX}<kind> (its kind not told to the robot)"
            )
        hidden = [k for k in objects if split_unknown(k)[1]]
        if hidden and (perception is None or not perception.uses_cameras):
            raise ValueError(
                f"objects with no model ({', '.join(hidden)}) are planned from what the cameras "
                "see: they need --perception depth"
            )
        check_scene_args(objects, initial, min_gap)
        if trials is None or trials < 1:
            raise ValueError(f"trials must be at least 1, got {trials}")
        run = {"seed": seed, "objects": list(objects), "scene_file": None,
               "scene_file_sha256": None}  # fmt: skip
    run["randomize"] = randomization.to_json()
    if initial not in INITIAL_POSES:
        raise ValueError(f"Unknown initial poses {initial!r}; valid: {INITIAL_POSES}")
    if initial != "lying":
        if scene_file is not None:
            raise ValueError("initial poses are for random scenes; a scene file gives its own")
        run["initial"] = initial
    if min_gap != CLEARANCE:
        if scene_file is not None:
            raise ValueError("min_gap is for random scenes; a scene file places its own objects")
        run["min_gap"] = float(min_gap)
    if path_search not in PATH_SEARCHES:
        raise ValueError(f"Unknown path search {path_search!r}; valid: {PATH_SEARCHES}")
    run["path_search"] = path_search
    if perception is not None and perception.uses_cameras:
        perception.check_kinds([split_unknown(k)[0] for k in objects or ()])
        run["perception"] = perception.to_json()
    return run, explicit, trials


class _Summary:
    """``summary.json`` of a run folder, rewritten as scenes finish.

    Its ``wall_s`` is the total wall time of all the runs that built the folder: the previous
    ``summary.json``'s ``wall_s`` (if the folder had one) plus this run's time; ``runs`` counts
    those runs (a rerun that finds every scene finished, ``counted`` False, adds neither). A run
    killed outright (SIGKILL) counts up to its last rewrite, which comes at most every
    ``SUMMARY_EVERY_S`` and less often when summarising takes long (:meth:`maybe_write`).
    """

    def __init__(
        self,
        folder: Path,
        rows: list[TrialRow],
        run: dict[str, Any],
        seed: int,
        trials: int,
        modes: Sequence[str],
        counted: bool,
    ) -> None:
        self.folder, self.rows, self.run = folder, rows, run
        self.seed, self.trials, self.modes = seed, trials, modes
        self.wall_before, runs_before = _previous_wall(folder)
        self.counted = counted or runs_before == 0  # a rerun with nothing left is not a run
        self.runs = runs_before + self.counted
        self.t0 = time.perf_counter()
        self.last_write, self.write_cost = -np.inf, 0.0

    def write(self) -> dict[str, Any]:
        """Write it now; returns it."""
        wall = self.wall_before + (time.perf_counter() - self.t0 if self.counted else 0.0)
        summary = summarize(select_rows(self.rows, self.seed, self.trials, self.modes), wall)
        summary["runs"] = self.runs
        summary["run"] = self.run
        data = (json.dumps(summary, indent=2) + "\n").encode()
        _write_atomic(self.folder / "summary.json", data)
        return summary

    def maybe_write(self) -> None:
        """Write it if ``SUMMARY_EVERY_S`` has passed since the last write, and ten times as
        long as that write took: so that a killed run's time still counts, but not after every
        scene of a long run, where summarising all the rows would come to cost more than the
        scenes."""
        now = time.perf_counter()
        if now - self.last_write >= max(SUMMARY_EVERY_S, 10.0 * self.write_cost):
            self.write()
            self.last_write, self.write_cost = now, time.perf_counter() - now


def _collect(
    path: Path,
    jobs: list[tuple],
    where: tuple[int, str, str | None],
    summary: _Summary,
    progress: bool,
    total: int,
    records: Path | None = None,
) -> None:
    """Run ``jobs`` where ``(workers, backend, address)`` say and append each scene's rows to
    ``path`` (and to ``summary.rows``) as it finishes, with a progress bar over ``total`` scenes
    if ``progress``; on Ctrl-C or an error the summary of the scenes finished so far is
    written. With ``records`` each scene's learning records are appended there first (a scene
    is finished when its rows are: a resume drops the records of one that is not)."""
    bar = None
    if progress:
        bar = tqdm(total=total, initial=total - len(jobs), unit="scene", file=sys.stderr,
                   desc="evaluate", smoothing=0.1)  # fmt: skip
    fn = _star if records is None else _star_candidates
    with (
        path.open("a") as fh,
        contextlib.ExitStack() as stack,
        _scene_results(jobs, *where, fn=fn) as results,
    ):
        rec = None if records is None else stack.enter_context(records.open("a"))
        try:
            for result in results:
                scene_rows = result if rec is None else result[0]
                if rec is not None:
                    rec.write("".join(json.dumps(r) + "\n" for r in result[1]))
                    rec.flush()
                for row in scene_rows:
                    fh.write(json.dumps(row) + "\n")
                fh.flush()
                summary.rows.extend(scene_rows)
                summary.maybe_write()
                if bar is not None:
                    bar.update(1)
        except BaseException:  # Ctrl-C or an error: the summary of the scenes finished so far
            summary.write()
            raise
        finally:
            if bar is not None:
                bar.close()


def load_ray_backend() -> Any:
    """The module :mod:`reorient.evaluation.ray_backend`, loaded on first use: Ray is an optional
    extra, and importing it takes about a second.

    Raises:
        RuntimeError: If Ray is not installed, saying how to install it.
    """
    try:
        return importlib.import_module("reorient.evaluation.ray_backend")
    except ModuleNotFoundError as err:
        if err.name != "ray":
            raise
        raise RuntimeError(
            "the ray backend needs Ray: pip install -e '.[ray]' (or use --backend local)"
        ) from None


@contextlib.contextmanager
def _scene_results(
    jobs: Sequence[tuple],
    workers: int,
    backend: str,
    address: str | None,
    fn: Callable[[tuple], Any] = _star,
) -> Iterator[Iterator[Any]]:
    """``fn`` of each job (its scene's rows; with :func:`_star_candidates` its rows and
    records), in the order they finish, from the chosen backend; the workers are stopped on
    leaving (a Ctrl-C, an error, or the end)."""
    if backend == "ray":
        ray_backend = load_ray_backend()
        with ray_backend.scene_results(fn, jobs, workers, address) as results:
            yield results
        return
    if workers == 1 or not jobs:
        yield map(fn, jobs)
        return
    # Workers ignore Ctrl-C: the parent stops them and says what was saved.
    pool = mp.get_context("spawn").Pool(
        workers, initializer=signal.signal, initargs=(signal.SIGINT, signal.SIG_IGN)
    )
    try:
        yield pool.imap_unordered(fn, jobs)
    finally:
        pool.terminate()
