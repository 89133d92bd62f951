"""Rigid grasp against rotational slippage over the same scenes, and the hand's clearance.

The comparison reads the rows of an ``evaluate --mode both`` run (``trials.jsonl``) and joins them
pose for pose on ``(seed, scene, object_index)``: scene ``i`` is drawn from ``(seed, i)`` alone, so
the two rows of a pair start from the same fallen pose. Per object class and mode it reports

- the success rate with its Wilson 95% interval;
- the fraction of poses the mode can plan at all: not labelled with a planning failure
  (:data:`PLANNING_FAILURES`, see :data:`reorient.rollout.judge.FAILURE_DESCRIPTIONS`);
- over the executed pivots: the median and minimum hand-to-table clearance (``hand_clearance_m``),
  the median clearance at the end of the pivot (``hand_clearance_end_m``), the median total wrist
  rotation (``wrist_rotation_deg``: the travel of joint 7, not the hand's change of orientation)
  and the median of the path's smallest manipulability index (``manipulability_min``);
- the poses only one mode solves.

Only paired poses count, so both modes are judged on exactly the same set. The path statistics
cover the pivots each mode executed, so a rigid median is over the poses rigid can reach.

The clearance is the height above the table of the lowest point of the hand's and fingers'
collision geoms along the planned pivot (:func:`hand_clearance`), which the scene runner stores
in every executed row. The tcp height (``min_tcp_height_m``) is no substitute: the tcp lies
between the fingertips, while the fingertips reach about 1 cm past it and the palm, with a rigid
grasp, swings back toward the table as the hand turns with the object. The minimum usually falls
where the fingers close, before anything turns, and so is nearly the same in both modes; the
clearance at the end of the pivot is where they differ.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from reorient.evaluation.stats import wilson_interval
from reorient.geometry.objects import ALL_KINDS
from reorient.planning.pivot import PIVOT_MODES
from reorient.rollout.judge import EXCLUDED_LABELS, PLANNING_FAILURES
from reorient.sim.sampling import PlacedObject, sample_scene, scene_rng

PoseKey = tuple[int, int, int]  # (seed, scene, object_index)


# --- The comparison ------------------------------------------------------------------------------


@dataclass(frozen=True)
class ModeStats:
    """One object class in one mode, over the paired poses.

    Attributes:
        object: Object kind.
        mode: Grasp model.
        trials: Paired poses of this class.
        successes: Poses that ended upright.
        success_rate: ``successes / trials``.
        ci95: Wilson 95% interval of the success rate, (low, high).
        plannable: Poses not labelled with a planning failure.
        plannable_fraction: ``plannable / trials``.
        executed: Poses whose pivot was executed (they carry the path statistics below).
        clearance_median_m: Median hand-to-table clearance of the executed pivots [m] (None: none).
        clearance_min_m: Smallest of them [m].
        clearance_end_median_m: Median clearance at the end of the pivot [m].
        wrist_rotation_median_deg: Median total rotation of joint 7 [deg].
        manipulability_median: Median over the executed pivots of each path's smallest index.
        failures: Failure label -> count.
    """

    object: str
    mode: str
    trials: int
    successes: int
    success_rate: float
    ci95: tuple[float, float]
    plannable: int
    plannable_fraction: float
    executed: int
    clearance_median_m: float | None
    clearance_min_m: float | None
    clearance_end_median_m: float | None
    wrist_rotation_median_deg: float | None
    manipulability_median: float | None
    failures: dict[str, int] = field(default_factory=dict)


@dataclass(frozen=True)
class Comparison:
    """The comparison of two grasp models over the same poses.

    Attributes:
        modes: The two modes, e.g. ``("rigid", "slip")``.
        stats: One entry per object class and mode, classes in ``ALL_KINDS`` order.
        only: Mode -> poses ``(seed, scene, object_index, object)`` that only this mode solves.
        pairs: Number of paired poses.
        unpaired: Rows left out because the other mode has no row for their pose.
    """

    modes: tuple[str, str]
    stats: tuple[ModeStats, ...]
    only: dict[str, tuple[tuple[int, int, int, str], ...]]
    pairs: int
    unpaired: int

    def get(self, kind: str, mode: str) -> ModeStats:
        """The statistics of one object class in one mode."""
        for s in self.stats:
            if s.object == kind and s.mode == mode:
                return s
        raise KeyError(f"no statistics for ({kind!r}, {mode!r})")


def is_plannable(row: Mapping[str, Any]) -> bool:
    """Whether a row's pose could be planned: no planning failure label, and an ``error`` only
    counts as planned when the pivot was executed (its path statistics are in the row)."""
    failure = row.get("failure") or ""
    if failure == "error":
        return row.get("manipulability_min") is not None
    return failure not in PLANNING_FAILURES


def pose_key(row: Mapping[str, Any]) -> PoseKey:
    """The pose a row belongs to: ``(seed, scene, object_index)``."""
    return (int(row.get("seed", 0)), int(row["scene"]), int(row["object_index"]))


def paired_rows(
    rows: Sequence[Mapping[str, Any]], modes: Sequence[str] = PIVOT_MODES
) -> list[tuple[dict[str, Any], dict[str, Any]]]:
    """Rows of two modes joined pose for pose, sorted by ``(seed, scene, object_index)``.

    Args:
        rows: Rows of ``trials.jsonl`` (:func:`reorient.evaluation.runner.read_rows`).
        modes: The two modes to pair, in the order of each returned tuple.

    Returns:
        ``(row_a, row_b)`` per pose present in both modes (poses that are not trials, e.g.
        already upright, are left out).

    Raises:
        ValueError: If ``modes`` is not two known modes, the rows hold fewer than both of them,
            no pose is in both, a pose appears twice in a mode, or a pair's object kinds differ.
    """
    a, b = _check_modes(rows, modes)
    by_mode: dict[str, dict[PoseKey, dict[str, Any]]] = {a: {}, b: {}}
    for r in rows:
        if r["mode"] in by_mode:
            key = pose_key(r)
            if key in by_mode[r["mode"]]:
                raise ValueError(f"pose {key} appears twice in mode {r['mode']!r}")
            by_mode[r["mode"]][key] = dict(r)
    keys = sorted(set(by_mode[a]) & set(by_mode[b]))
    if not keys:
        raise ValueError(f"no pose has rows in both modes {a!r} and {b!r}")
    pairs = []
    for key in keys:
        ra, rb = by_mode[a][key], by_mode[b][key]
        if ra["failure"] in EXCLUDED_LABELS or rb["failure"] in EXCLUDED_LABELS:
            continue  # not a trial (already upright)
        if ra["object"] != rb["object"]:
            raise ValueError(
                f"pose {key}: object {ra['object']!r} in {a!r} but {rb['object']!r} in {b!r}; "
                "were the two modes run with the same --objects and --seed?"
            )
        pairs.append((ra, rb))
    return pairs


def _check_modes(rows: Sequence[Mapping[str, Any]], modes: Sequence[str]) -> tuple[str, str]:
    modes = tuple(modes)
    if len(modes) != 2 or modes[0] == modes[1] or any(m not in PIVOT_MODES for m in modes):
        raise ValueError(f"modes must be two different modes of {PIVOT_MODES}, got {modes}")
    present = sorted({r["mode"] for r in rows})
    missing = [m for m in modes if m not in present]
    if missing:
        raise ValueError(
            f"the rows hold mode(s) {present} but not {missing}; the comparison needs both "
            f"{modes[0]!r} and {modes[1]!r} on the same scenes (evaluate --mode both)"
        )
    return modes[0], modes[1]


def _values(rows: Sequence[Mapping[str, Any]], key: str) -> list[float]:
    return [float(r[key]) for r in rows if r.get(key) is not None]


def _median(vals: list[float]) -> float | None:
    return float(np.median(vals)) if vals else None


def _mode_stats(kind: str, mode: str, sel: Sequence[Mapping[str, Any]]) -> ModeStats:
    n = len(sel)
    k = sum(bool(r["success"]) for r in sel)
    planned = sum(is_plannable(r) for r in sel)
    clear = _values(sel, "hand_clearance_m")
    failures: dict[str, int] = {}
    for r in sel:
        if not r["success"]:
            failures[r["failure"]] = failures.get(r["failure"], 0) + 1
    return ModeStats(
        object=kind,
        mode=mode,
        trials=n,
        successes=k,
        success_rate=k / n,
        ci95=wilson_interval(k, n),
        plannable=planned,
        plannable_fraction=planned / n,
        executed=sum(r.get("manipulability_min") is not None for r in sel),
        clearance_median_m=_median(clear),
        clearance_min_m=min(clear) if clear else None,
        clearance_end_median_m=_median(_values(sel, "hand_clearance_end_m")),
        wrist_rotation_median_deg=_median(_values(sel, "wrist_rotation_deg")),
        manipulability_median=_median(_values(sel, "manipulability_min")),
        failures=dict(sorted(failures.items())),
    )


def compare_modes(
    rows: Sequence[Mapping[str, Any]], modes: Sequence[str] = PIVOT_MODES
) -> Comparison:
    """Compare two grasp models on the poses both were run on (see the module docstring).

    Args:
        rows: Rows of a ``--mode both`` evaluation (:func:`reorient.evaluation.runner.read_rows`).
        modes: The two modes, e.g. ``("rigid", "slip")``.

    Raises:
        ValueError: As :func:`paired_rows`, e.g. for rows that hold only one mode.
    """
    pairs = paired_rows(rows, modes)
    a, b = _check_modes(rows, modes)
    mine = sum(r["mode"] in (a, b) for r in rows)
    kinds = [k for k in ALL_KINDS if any(ra["object"] == k for ra, _ in pairs)]
    stats = []
    for kind in kinds:
        sel = [p for p in pairs if p[0]["object"] == kind]
        for j, mode in enumerate((a, b)):
            stats.append(_mode_stats(kind, mode, [p[j] for p in sel]))
    only: dict[str, tuple[tuple[int, int, int, str], ...]] = {}
    for j, mode in enumerate((a, b)):
        only[mode] = tuple(
            (*pose_key(p[j]), p[j]["object"])
            for p in pairs
            if p[j]["success"] and not p[1 - j]["success"]
        )
    return Comparison((a, b), tuple(stats), only, len(pairs), mine - 2 * len(pairs))


def scene_objects(rows: Sequence[Mapping[str, Any]]) -> dict[PoseKey, PlacedObject]:
    """The object and initial pose of every pose in ``rows``, drawn again from its seed.

    Scene ``i`` of a run with seed ``S`` is ``sample_scene(kinds, scene_rng(S, i))`` with the
    scene's object kinds in ``object_index`` order, so the rows alone give back the object's
    dimensions and its pose before settling (random scenes only, not a ``--scene-file`` run).

    Raises:
        ValueError: If a scene's object indices are not ``0..k-1`` or its labels do not match
            the redrawn objects (the rows come from another sampler or a scene file).
    """
    scenes: dict[tuple[int, int], dict[int, Mapping[str, Any]]] = {}
    for r in rows:
        seed, scene, index = pose_key(r)
        scenes.setdefault((seed, scene), {})[index] = r
    out: dict[PoseKey, PlacedObject] = {}
    for (seed, scene), by_index in sorted(scenes.items()):
        if sorted(by_index) != list(range(len(by_index))):
            raise ValueError(f"scene {scene}: object indices {sorted(by_index)} are not 0..k-1")
        kinds = [by_index[i]["object"] for i in range(len(by_index))]
        placed = sample_scene(kinds, scene_rng(seed, scene))
        for i, p in enumerate(placed):
            label = by_index[i].get("label")
            if label is not None and label != p.spec.label():
                raise ValueError(
                    f"scene {scene} object {i}: row says {label!r}, seed gives {p.spec.label()!r}"
                )
            out[(seed, scene, i)] = p
    return out
