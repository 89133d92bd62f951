"""The learning data: one record per grasp candidate the pivot planner considered.

``python -m reorient dataset`` (:func:`reorient.evaluation.runner.evaluate` with
``candidates=True``) runs scenes exactly as ``evaluate`` does, the same rows in ``trials.jsonl``,
and writes beside them ``candidates.jsonl``: for every object, every grasp its planning considered
(:class:`reorient.planning.pivot.Candidate`, collected by ``plan_pivot(candidates=...)``, which
changes nothing that is planned), with what is known of the object and the scene when it was
planned and, for a candidate whose pivot was executed, what became of the object. At the end the
records are also written column by column to ``candidates.npz`` (:func:`write_npz`, compressed
NumPy; :func:`load_columns` reads either file).

:class:`CandidateRecord` names every key with its unit. The records are deterministic per
``(seed, scene)`` like the rows, resumable like them (a scene's records are appended with its
rows; an unfinished scene's are dropped on a resume and written again), and keyed by
``(mode, scene, object_index, k)``, ``k`` the candidate's place in its object's handling.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any, TypedDict, get_args, get_type_hints

import numpy as np

from reorient.planning.analytic_ik import branch_of
from reorient.planning.pivot import Candidate
from reorient.rollout.results import Considered, ObjectResult, SceneResult
from reorient.sim.physics import Physics

#: The file of an evaluation folder that holds the records, one JSON object per line.
CANDIDATES_FILE = "candidates.jsonl"
#: The same records column by column (:func:`write_npz`).
CANDIDATES_NPZ = "candidates.npz"


class CandidateRecord(TypedDict):
    """One grasp candidate of one object, with its context and outcome."""

    # Where it comes from.
    scene: int  # scene index in the run
    seed: int  # run seed
    mode: str  # grasp model, "rigid" or "slip"
    object_index: int  # index of the object in its scene
    k: int  # its place among the candidates of its object's handling (0: the first)
    attempt: int  # the object's attempt it was planned in (1: the first)
    pivot: int  # pivots of the object's plan executed before it (0: the first pivot)
    # The object, as the scene started.
    object: str  # object kind
    size_x_m: float  # side lengths of its box along its body axes [m]
    size_y_m: float
    size_z_m: float
    mass_kg: float  # its mass, the scene's mass factor applied [kg]
    initial_x_m: float  # its origin, world x [m] (robot base at 0)
    initial_y_m: float  # ... world y [m]
    initial_heading_deg: float  # direction of its first upright axis in the table plane [deg]
    initial_tilt_deg: float  # its tilt from upright [deg]
    initial_height_m: float  # its height as it lay (vertical extent of its box) [m]
    initial_gap_m: float | None  # gap to the nearest neighbour's outline [m] (null: alone)
    # The candidate (reorient.planning.pivot.Candidate).
    edge: int  # OBB edge pivoted about
    theta_deg: float  # pivot angle [deg]
    edge_distance_m: float  # horizontal distance of the edge's midpoint from the base [m]
    rolling: bool  # the object rolls on a rounded rim
    rank: int  # the grasp's place in its edge's order (0: tried first)
    closing_sign: int  # +1: the fingers close along the edge axis, -1: against it
    width_m: float  # object width between the pads [m]
    height_m: float  # tcp height at the grasp above the table [m]
    pitch_deg: float  # the hand's approach axis from straight down [deg]
    lever_m: float  # distance of the grasp point from the pivot axis [m]
    search: str  # the planner's pass, "local" or "grid"
    verdict: str  # "feasible", "screened", "not_finished" or a failure label ("ik", "plan")
    detail: str  # why it failed, in words
    blockers: int  # other objects its collision checks met
    duration_s: float | None  # the pivot's duration if its path was solved [s]
    branch: int  # arm branch of its grasp configuration (-1: none solved)
    grasp_distance_m: float  # horizontal distance of the grasp point (tcp) from the base [m]
    reach_nodes: int  # fewest (q7, branch) IK solutions over its screened poses (-1: unscreened)
    clearance_m: float | None  # its open fingers' clearance to the nearest neighbour [m]
    chosen: bool  # the grasp of the plan the planner returned
    executed: bool  # its pivot was executed
    # The scene's physics factors (reorient.sim.physics), as in the rows.
    rand_table_friction: float
    rand_object_friction: float
    rand_pad_friction: float
    rand_mass_scale: float
    rand_size_scale: float
    rand_hinge_damping: float
    rand_hinge_frictionloss: float
    rand_actuator_gain_scale: float
    rand_gripper_force_scale: float
    rand_pose_noise_m: float
    rand_yaw_noise_deg: float
    rand_timestep: float
    # What became of the object, for an executed candidate (null otherwise).
    success: bool | None  # the object's final judgement
    failure: str | None  # its failure label ("" on success)
    position_error_m: float | None  # its final position error [m]
    grasp_drift_m: float | None  # this pivot's largest motion of the grasp in the object [m]


#: Every key of a record, in order.
RECORD_KEYS: tuple[str, ...] = tuple(CandidateRecord.__annotations__)
#: The initial-pose keys a record copies from its object's row extras.
_INITIAL_KEYS = tuple(k for k in RECORD_KEYS if k.startswith("initial_"))


def _num(x: Any) -> Any:
    if isinstance(x, (float, np.floating)):
        return None if not np.isfinite(x) else round(float(x), 6)
    if isinstance(x, (np.integer, np.bool_)):
        return x.item()
    return x


def _candidate(c: Candidate) -> dict[str, Any]:
    """A candidate's record fields: its grasp configuration named by its arm branch."""
    fields = dataclasses.asdict(c)
    fields["branch"] = branch_of(fields.pop("q_grasp"))
    return fields


def _outcome(res: ObjectResult, c: Considered) -> dict[str, Any]:
    if not c.executed:
        return {"success": None, "failure": None, "position_error_m": None, "grasp_drift_m": None}
    m = res.metrics
    drifts = res.extras.get("pivot_drift_m", [])
    return {
        "success": None if m is None else bool(m.success),
        "failure": None if m is None else m.failure,
        "position_error_m": None if m is None else m.position_error_m,
        "grasp_drift_m": drifts[c.pivot] if c.pivot < len(drifts) else None,
    }


def candidate_records(
    result: SceneResult, scene: int, seed: int, physics: Physics | None = None
) -> list[CandidateRecord]:
    """The records of every object of a judged scene (``physics``: its factors, None: nominal),
    in object order, each object's candidates in the order they were considered."""
    factors = (physics or Physics()).as_row()
    records = []
    for res in result.objects:
        spec = result.scene.objects[res.index]
        size = spec.extents
        base = {
            "scene": scene, "seed": seed, "mode": res.mode, "object_index": res.index,
            "object": res.kind, "size_x_m": size[0], "size_y_m": size[1], "size_z_m": size[2],
            "mass_kg": spec.mass * factors["rand_mass_scale"],
            **{k: res.extras.get(k) for k in _INITIAL_KEYS},
        }  # fmt: skip
        for k, c in enumerate(res.candidates):
            record = {
                **base, "k": k, "attempt": c.attempt, "pivot": c.pivot,
                **_candidate(c.candidate), "executed": c.executed,
                **factors, **_outcome(res, c),
            }  # fmt: skip
            records.append({key: _num(record[key]) for key in RECORD_KEYS})
    return records  # type: ignore[return-value]


def read_records(folder: str | Path) -> list[CandidateRecord]:
    """The records of ``folder/candidates.jsonl`` (a line cut short by a kill is skipped)."""
    out = []
    for line in (Path(folder) / CANDIDATES_FILE).read_text().splitlines():
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return out


def load_columns(folder: str | Path) -> dict[str, np.ndarray]:
    """The records of ``folder`` column by column (``candidates.npz`` if written, else from
    ``candidates.jsonl``): one array per key of :class:`CandidateRecord`, numbers as float (NaN
    for null), flags as bool (null as False), text as str."""
    path = Path(folder) / CANDIDATES_NPZ
    if path.exists():
        with np.load(path, allow_pickle=False) as npz:
            return {k: npz[k] for k in RECORD_KEYS}
    return _columns(read_records(folder))


def _columns(records: list[CandidateRecord]) -> dict[str, np.ndarray]:
    hints = get_type_hints(CandidateRecord)
    cols: dict[str, np.ndarray] = {}
    for key in RECORD_KEYS:
        values = [r[key] for r in records]  # type: ignore[literal-required]
        kind = next(t for t in get_args(hints[key]) or (hints[key],) if t is not type(None))
        if kind is str:
            cols[key] = np.array(["" if v is None else v for v in values], dtype=str)
        elif kind is bool:
            cols[key] = np.array([bool(v) for v in values], dtype=bool)
        elif kind is int and None not in values:
            cols[key] = np.array(values, dtype=np.int64)
        else:
            cols[key] = np.array([np.nan if v is None else v for v in values], dtype=float)
    return cols


def write_npz(folder: str | Path) -> Path:
    """Write ``folder/candidates.npz`` from ``folder/candidates.jsonl`` (:func:`load_columns`'
    arrays, compressed); returns its path."""
    path = Path(folder) / CANDIDATES_NPZ
    np.savez_compressed(path, **_columns(read_records(folder)))  # type: ignore[arg-type]
    return path


__all__ = [
    "CANDIDATES_FILE",
    "CANDIDATES_NPZ",
    "RECORD_KEYS",
    "CandidateRecord",
    "candidate_records",
    "load_columns",
    "read_records",
    "write_npz",
]
