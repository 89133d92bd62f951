"""Provenance of a committed result: the ``manifest.json`` written beside it.

A manifest records what made a result and where: the exact command, the code commit (and
whether tracked code differed from it), the versions of the libraries the results depend on, the
wall time, the CPU model and the usable cores, and when the run started (UTC). It is written by
``scripts/studies.py`` into every result folder it regenerates (``<stem>.manifest.json`` beside a
single-file result). Standard library only: nothing here loads the simulator.

Example::

    from reorient.evaluation.manifest import write_manifest

    write_manifest("runs/study/manifest.json", ["python", "-m", "reorient", "evaluate"],
                   wall_s=1196.0)
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
from collections.abc import Mapping, Sequence
from datetime import datetime, timezone
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

#: The distributions whose versions a manifest records (those not installed are left out), in
#: addition to ``python``.
PACKAGES = (
    "mujoco",
    "numpy",
    "scipy",
    "mink",
    "pytransform3d",
    "trimesh",
    "ompl",
    "ruckig",
    "rerun-sdk",
    "frankik",
)
#: The repository root (this file is ``reorient/evaluation/manifest.py``).
REPO_ROOT = Path(__file__).resolve().parents[2]
#: Paths left out of the ``dirty`` check: results are what a run writes, not its code.
NOT_CODE = ("data/results",)


def _git(args: Sequence[str], cwd: Path) -> str | None:
    """Stdout of ``git args`` in ``cwd`` (stripped), or None when git or the checkout is missing."""
    try:
        out = subprocess.run(
            ["git", *args], cwd=cwd, capture_output=True, text=True, check=True, timeout=30
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip()


def code_commit(repo: str | os.PathLike[str] = REPO_ROOT) -> dict[str, Any]:
    """The code's commit and whether tracked files differ from it.

    Args:
        repo: A folder inside the git checkout (default: the one holding this package).

    Returns:
        ``{"commit": sha, "dirty": bool}``: ``git rev-parse HEAD`` and whether
        ``git status --porcelain --untracked-files=no`` lists any tracked file outside
        ``data/results`` (regenerated results are not code changes). Both are None outside a git
        checkout (an installed wheel) or without git.
    """
    cwd = Path(repo)
    sha = _git(["rev-parse", "HEAD"], cwd)
    if not sha:
        return {"commit": None, "dirty": None}
    excludes = [f":(exclude,top){p}" for p in NOT_CODE]
    status = _git(["status", "--porcelain", "--untracked-files=no", "--", ":/", *excludes], cwd)
    return {"commit": sha, "dirty": None if status is None else bool(status)}


def package_versions(names: Sequence[str] = PACKAGES) -> dict[str, str]:
    """Installed versions of ``names`` (missing ones left out) and of Python itself.

    Args:
        names: Distribution names, as pip spells them (``rerun-sdk``).

    Returns:
        ``{name: version}`` for each installed distribution, then ``"python": "3.x.y"``.
    """
    out: dict[str, str] = {}
    for name in names:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            continue
    out["python"] = platform.python_version()
    return out


def cpu_model() -> str:
    """The CPU's model name from ``/proc/cpuinfo``, else what :mod:`platform` knows.

    Returns:
        E.g. ``"AMD EPYC 7B13"``; ``platform.processor()`` or ``platform.machine()`` where there
        is no ``/proc/cpuinfo`` (not Linux) or it names no model.
    """
    cpuinfo = Path("/proc/cpuinfo")
    try:
        lines = cpuinfo.read_text().splitlines() if cpuinfo.exists() else []
    except OSError:
        lines = []
    for line in lines:
        if line.startswith("model name") and ":" in line:
            return line.split(":", 1)[1].strip()
    return platform.processor() or platform.machine()


def usable_cores() -> int:
    """The CPU cores this process may run on (its affinity mask; all of them off Linux)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def utc_now() -> str:
    """The current time in UTC as ISO 8601, to the second (``2026-01-02T03:04:05+00:00``)."""
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def write_manifest(
    path: str | os.PathLike[str],
    command: Sequence[str],
    wall_s: float,
    *,
    started: str | None = None,
    code: Mapping[str, Any] | None = None,
    extra: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Write a result's ``manifest.json`` (its parent folder is created if missing).

    Args:
        path: The file to write, e.g. ``data/results/study/manifest.json``.
        command: The exact argv that made the result.
        wall_s: The command's wall time in seconds.
        started: When it started (ISO 8601, UTC); default: now.
        code: :func:`code_commit` taken when the run started (the tree may change while it
            runs); default: taken now.
        extra: More keys to record (e.g. ``outputs``); they cannot replace the standard ones.

    Returns:
        The manifest written: ``command`` (list of str), ``commit`` (str or None), ``dirty``
        (bool or None), ``packages`` ({name: version}), ``wall_s`` (float), ``cpu``
        (``{"model": str, "usable_cores": int}``), ``started`` (str), then ``extra``.
    """
    code = code_commit() if code is None else code
    manifest: dict[str, Any] = {
        "command": [str(a) for a in command],
        "commit": code.get("commit"),
        "dirty": code.get("dirty"),
        "packages": package_versions(),
        "wall_s": round(float(wall_s), 3),
        "cpu": {"model": cpu_model(), "usable_cores": usable_cores()},
        "started": utc_now() if started is None else started,
    }
    clash = sorted(set(extra or {}) & set(manifest))
    if clash:
        raise ValueError(f"extra keys {clash} would replace the manifest's own")
    manifest.update(extra or {})
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(manifest, indent=2) + "\n")
    return manifest
