"""Regenerate every committed result under ``data/results`` with one command.

The table :data:`STUDIES` is the one place that says which command makes which committed result
(folders and single JSON files). Each study runs into a fresh staging folder next to its target
(``ROOT/.studies-<name>-*``); only when its command has exited 0 and written all of its outputs
are they moved into place, each replacing the committed one, so an interrupted or failed run
leaves the committed results as they were. Every result gets its provenance: ``manifest.json``
inside a result folder, ``<stem>.manifest.json`` beside a single-file result (see
:func:`reorient.evaluation.manifest.write_manifest`: the command, code commit, package versions,
wall time, CPU model and start time). The manifest's ``command`` is the argv as run, with the
staging folder written as the folder the results were moved to, so it is the command that writes
them in place.

After each study it prints ``name: wall time``, and at the end the total. All of it takes about
3 h 10 min on 2 cores (on an AMD EPYC: 2 h 17 min for every study but the sweeps and the speed
files, the critic's 43 min among them; the sweeps 52 min; the speed files and the critic's
timing pair 10 min; docs/speed.md); ``--only`` picks studies. A failed study stops the run with
its exit status; the studies before it are already in place.

Usage::

    .venv/bin/python scripts/studies.py                    # everything, in the table's order
    .venv/bin/python scripts/studies.py --list             # names, outputs and commands
    .venv/bin/python scripts/studies.py --only upside_down,benchmark --workers 4
    .venv/bin/python scripts/studies.py --out runs/results --dry-run
    make studies                                           # the same as the first line
"""

from __future__ import annotations

import argparse
import os
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from reorient.evaluation.manifest import code_commit, utc_now, write_manifest

#: The repository root: every command runs there.
REPO = Path(__file__).resolve().parents[1]
#: Where the committed results live.
DEFAULT_ROOT = REPO / "data" / "results"
#: Prefix of the staging folders inside ROOT (removed when a study ends, done or not).
STAGE_PREFIX = ".studies-"


@dataclass(frozen=True)
class Study:
    """One committed result and the command that makes it.

    Attributes:
        name: What ``--only`` selects it by.
        outputs: What it writes, relative to ROOT: folders, or ``*.json`` files.
        command: The command line, split as a shell would (:func:`shlex.split`), with
            placeholders ``{py}`` (this Python), ``{root}`` (the folder its outputs go to),
            ``{workers}`` (``--workers``) and ``{one_and_workers}`` (``1`` and ``--workers``,
            comma-separated: the benchmark's worker counts).
        about: One line on what it is.
    """

    name: str
    outputs: tuple[str, ...]
    command: str
    about: str

    def argv(self, py: str, root: str, workers: int) -> list[str]:
        """The command with its placeholders filled in."""
        fill = {
            "py": py,
            "root": root,
            "workers": str(workers),
            "one_and_workers": ",".join(str(k) for k in sorted({1, workers})),
        }
        return [part.format(**fill) for part in shlex.split(self.command)]


#: The shell scripts below take OUT as their argument and WORKERS and PY from the environment.
_SHELL = "env WORKERS={workers} PY={py} bash scripts/"

#: Every committed result, in the order they run: the studies the tests replay first, the
#: timings next (on a machine with nothing else running), the reference planner's study and the
#: sweeps (the longest) last. --no-progress and --no-plots change no result (plots/ is not
#: committed).
STUDIES: tuple[Study, ...] = (
    Study(
        "study",
        ("study",),
        "{py} -m reorient evaluate --mode both --objects cuboid,cylinder,bottle --trials 300 "
        "--seed 0 --workers {workers} --no-progress --no-plots --out {root}/study",
        "the full study: 300 random scenes of three objects, both grasp models (docs/results.md)",
    ),
    Study(
        "randomized",
        ("randomized",),
        "{py} -m reorient evaluate --mode both --objects cuboid,cylinder,bottle --trials 300 "
        "--seed 2 --workers {workers} --no-progress --no-plots --randomize "
        "data/randomize/isaaclab_like.toml --out {root}/randomized",
        "the randomised study: 300 scenes, every physics factor drawn (docs/robustness.md)",
    ),
    Study(
        "perception",
        ("perception",),
        _SHELL + "perception_studies.sh {root} main",
        "slip planned from the depth camera: 300 scenes",
    ),
    Study(
        "perception_noise",
        ("perception_noise",),
        _SHELL + "perception_studies.sh {root} noise",
        "slip planned from the depth camera: 50 scenes per depth noise and segmenter",
    ),
    Study(
        "any_object",
        ("any_object",),
        _SHELL + "any_object_study.sh {root}",
        "three YCB sets and the primitives from their resting poses, 100 scenes each",
    ),
    Study(
        "any_object_depth",
        ("any_object_depth",),
        _SHELL + "any_object_depth_study.sh {root}",
        "the any-object study's slip scenes planned from the depth camera (docs/perception.md)",
    ),
    Study(
        "unknown_object",
        ("unknown_object",),
        _SHELL + "unknown_object_study.sh {root}",
        "the any-object depth scenes with the scans' kinds hidden: planned from what the cameras "
        "see (docs/perception.md)",
    ),
    Study(
        "crowded",
        ("crowded",),
        _SHELL + "crowded_study.sh {root}",
        "crowded tables: 200 scenes of four or five objects 5 mm apart, both grasp models",
    ),
    Study(
        "critic",
        ("critic",),
        _SHELL + "critic_study.sh {root}",
        "the learned critic: its data, itself, held-out metrics, runs with it (docs/learning.md)",
    ),
    Study(
        "upside_down",
        ("upside_down.json",),
        "{py} scripts/upside_down.py --trials 30 --seed 0 --json {root}/upside_down.json",
        "objects upside down alone on the table, 30 trials per kind and model (one process)",
    ),
    Study(
        "benchmark",
        ("benchmark.json",),
        "{py} scripts/benchmark.py --workers {one_and_workers} --ray-workers {workers} "
        "--json {root}/benchmark.json --json-key after",
        "step rate, where a scene's time goes, throughput with 1 and K workers (docs/speed.md)",
    ),
    Study(
        "benchmark_local",
        ("benchmark_local.json",),
        "{py} scripts/benchmark.py --path-search local --workers {one_and_workers} --ray-workers "
        "{workers} --json {root}/benchmark_local.json",
        "the same with the local search only, the planner before the grid search (docs/speed.md)",
    ),
    Study(
        "throughput",
        ("throughput.json",),
        "{py} scripts/benchmark.py --sections eval --eval-scenes 12 --workers {one_and_workers} "
        "--ray-workers {workers} --json {root}/throughput.json",
        "evaluation throughput, local processes and Ray, 12 scenes per mode (docs/scale_out.md)",
    ),
    Study(
        "throughput_40",
        ("throughput_40.json",),
        "{py} scripts/benchmark.py --sections eval --eval-scenes 40 --workers {workers} "
        "--ray-workers {workers} --json {root}/throughput_40.json",
        "the same over 40 scenes per mode, K workers only (docs/scale_out.md)",
    ),
    Study(
        "critic_timing",
        ("critic_timing",),
        _SHELL + "critic_timing.sh {root}",
        "60 randomised scenes without and with the committed critic, one after the other "
        "(docs/learning.md)",
    ),
    Study(
        "study_local",
        ("study_local",),
        "{py} -m reorient evaluate --mode both --objects cuboid,cylinder,bottle --trials 300 "
        "--seed 0 --workers {workers} --no-progress --no-plots --path-search local "
        "--out {root}/study_local",
        "the study's scenes planned with the local search only, the reference (docs/speed.md)",
    ),
    Study(
        "sweeps",
        ("sweeps",),
        _SHELL + "sweeps.sh {root}",
        "five one-factor sweeps, 100 scenes per value (docs/robustness.md)",
    ),
)
NAMES = tuple(s.name for s in STUDIES)


class StudyFailed(RuntimeError):
    """A study's command failed or did not write all of its outputs."""

    def __init__(self, message: str, status: int = 1) -> None:
        super().__init__(message)
        self.status = status


def shown(path: Path) -> str:
    """``path`` relative to the repository when inside it (commands run there), else absolute."""
    path = Path(os.path.abspath(path))
    return str(path.relative_to(REPO)) if path.is_relative_to(REPO) else str(path)


def python_exe() -> str:
    """This interpreter as the commands call it (``.venv/bin/python``; symlinks not resolved,
    so a venv stays a venv)."""
    return shown(Path(sys.executable))


def manifest_name(output: str) -> str:
    """Where an output's manifest goes, relative to ROOT: inside a folder, beside a file."""
    path = Path(output)
    if path.suffix == ".json":
        return str(path.with_name(f"{path.stem}.manifest.json"))
    return str(path / "manifest.json")


def hms(seconds: float) -> str:
    """``1196.3`` -> ``1196 s (0:19:56)``."""
    s = round(seconds)
    return f"{seconds:.0f} s ({s // 3600}:{s // 60 % 60:02d}:{s % 60:02d})"


def _replace(src: Path, dst: Path, trash: Path) -> None:
    """Move ``src`` onto ``dst``; a folder already at ``dst`` goes into ``trash`` first."""
    dst.parent.mkdir(parents=True, exist_ok=True)
    if dst.is_dir() and not dst.is_symlink():
        dst.rename(trash / f"old-{dst.name}")
    os.replace(src, dst)


def run_study(study: Study, root: Path, workers: int) -> float:
    """Run one study into a staging folder in ``root``, write its manifests, move it into place.

    Args:
        study: The entry of :data:`STUDIES`.
        root: Where its outputs go (``data/results``).
        workers: Passed to its command.

    Returns:
        The command's wall time in seconds.

    Raises:
        StudyFailed: The command exited non-zero or left an output unwritten; nothing in ``root``
            was touched.
    """
    py = python_exe()
    root.mkdir(parents=True, exist_ok=True)
    code, started = code_commit(REPO), utc_now()
    stage = Path(tempfile.mkdtemp(prefix=f"{STAGE_PREFIX}{study.name}-", dir=root))
    try:
        copied = {}
        for o in study.outputs:  # a single-file result may keep keys of its own (the
            if (root / o).is_file():  # benchmark's "before"): its command starts from a copy
                shutil.copy2(root / o, stage / o)
                copied[o] = (stage / o).stat().st_mtime_ns
        argv = study.argv(py, shown(stage), workers)
        print(f"== {study.name}: {shlex.join(argv)}", flush=True)
        t0 = time.perf_counter()
        status = subprocess.run(argv, cwd=REPO, check=False).returncode
        wall = time.perf_counter() - t0
        if status != 0:
            raise StudyFailed(
                f"{study.name}: exit status {status} after {hms(wall)}",
                status if status > 0 else 128 - status,  # killed by signal -status
            )
        missing = [
            o
            for o in study.outputs
            if not (stage / o).exists() or copied.get(o) == (stage / o).stat().st_mtime_ns
        ]
        if missing:
            raise StudyFailed(f"{study.name}: its command did not write {', '.join(missing)}")
        command = study.argv(py, shown(root), workers)
        outputs = [shown(root / o) for o in study.outputs]
        for o in study.outputs:
            write_manifest(stage / manifest_name(o), command, wall, started=started, code=code,
                           extra={"outputs": outputs})  # fmt: skip
        trash = Path(tempfile.mkdtemp(prefix="trash-", dir=stage))
        for o in study.outputs:
            entries = [o] if (stage / o).is_dir() else [o, manifest_name(o)]
            for e in entries:
                _replace(stage / e, root / e, trash)
        return wall
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """The command line (see ``--help``); unknown ``--only`` names exit 2 in one line."""
    p = argparse.ArgumentParser(
        prog="studies.py",
        description=(__doc__ or "").split("\n\n")[0],
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument(
        "--only",
        default=None,
        metavar="NAME[,NAME]",
        help=f"run only these, in the table's order (valid: {', '.join(NAMES)})",
    )
    p.add_argument(
        "--list",
        action="store_true",
        help="print each study's name, outputs and command; run nothing",
    )
    p.add_argument("--workers", type=int, default=2, help="worker processes, passed to each")
    p.add_argument(
        "--out",
        type=Path,
        default=DEFAULT_ROOT,
        metavar="ROOT",
        help="where the result folders and files go",
    )
    p.add_argument("--dry-run", action="store_true", help="print what would run; run nothing")
    args = p.parse_args(argv)  # fmt: skip
    if args.workers < 1:
        p.exit(2, f"{p.prog}: --workers must be at least 1, not {args.workers}\n")
    if args.only is None:
        args.studies = list(STUDIES)
    else:
        picked = {n.strip() for n in args.only.split(",") if n.strip()}
        unknown = sorted(picked - set(NAMES))
        if unknown or not picked:
            p.exit(2, f"{p.prog}: unknown study {', '.join(unknown) or repr(args.only)}; "
                      f"valid: {', '.join(NAMES)}\n")  # fmt: skip
        args.studies = [s for s in STUDIES if s.name in picked]
    args.out = Path(os.path.abspath(args.out))
    return args


def main(argv: Sequence[str] | None = None) -> int:
    """List, dry-run or run the selected studies; 0 when all of them ran."""
    args = parse_args(argv)
    py, root = python_exe(), shown(args.out)
    if args.list:
        for s in args.studies:
            print(s.name)
            print(f"  outputs: {' '.join(shown(args.out / o) for o in s.outputs)}")
            print(f"  command: {shlex.join(s.argv(py, root, args.workers))}")
            print(f"  about: {s.about}")
        return 0
    if args.dry_run:
        for s in args.studies:
            stage = shown(args.out / f"{STAGE_PREFIX}{s.name}-XXXXXXXX")
            print(f"{s.name}: would run {shlex.join(s.argv(py, stage, args.workers))}")
            moved = ", ".join(f"{o} (+ {manifest_name(o)})" for o in s.outputs)
            print(f"  then move into {root}: {moved}")
        return 0
    walls: dict[str, float] = {}
    t0 = time.perf_counter()
    try:
        for s in args.studies:
            walls[s.name] = run_study(s, args.out, args.workers)
            print(f"{s.name}: {hms(walls[s.name])}", flush=True)
    except StudyFailed as exc:
        print(f"{exc}; its committed results are untouched", file=sys.stderr)
        print(f"total: {hms(time.perf_counter() - t0)} ({len(walls)} of "
              f"{len(args.studies)} done)", file=sys.stderr)  # fmt: skip
        return exc.status
    except KeyboardInterrupt:
        print("interrupted; the running study's committed results are untouched",
              file=sys.stderr)  # fmt: skip
        return 130
    print(f"total: {hms(time.perf_counter() - t0)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
