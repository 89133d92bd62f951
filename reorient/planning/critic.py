"""A learned critic of grasp candidates: the chance that a candidate plans, and that its pivot,
once executed, stands the object up.

The critic ranks; it never decides. :func:`reorient.planning.pivot.plan_pivot` given a
``ranker`` tries the candidates (every edge's grasps) the critic finds more likely to fail than
not (``RANKER_DEFER_BELOW``) after the others, which keep the planner's fixed order (the edge
farthest from the base first, each edge's family in order), and every model-based check (the
closed-form screen, IK, collisions, limits) still decides whether a candidate is feasible: with
the critic the planner finds the same set of feasible plans, in another order, and keeps the
first it finishes.

What it sees is what the planner knows when it plans (:data:`FEATURES`): the object's box and
nominal mass, how it lies (where, its heading and tilt, its axis against the radial direction,
its height), its gap to the nearest neighbour, the grasp model, and the candidate's own geometry
and what the planner's cheap passes found of it (:class:`Candidate`'s edge, pivot angle, grasp
width, height, pitch, lever arm, the grasp point's distance from the base, how deep inside the
arm's reach the closed-form screen found it, its fingers' clearance to the nearest neighbour):
nothing that costs a path solve. Not the scene's physics factors: a real robot
does not know its table's friction, and a critic that read them would be judged on what it
cannot have. Not the object's kind either, so that it can be judged on kinds it was not trained
on (the box and mass stand for the shape).

Two gradient-boosted classifiers (scikit-learn's ``HistGradientBoostingClassifier``, which takes
the missing gap of an object alone as it is):

- ``plans``: trained on the candidates whose path the planner solved or tried to (not the ones
  the closed form screened out, which cost nothing to rule out), labelled feasible or not;
- ``succeeds``: trained on the executed candidates, labelled by their object's final judgement.

A candidate's score is the product of the two. Training data: the records of ``python -m
reorient dataset`` (:mod:`reorient.evaluation.dataset`), the candidates of each object's first
attempt at its first pivot (whose object was where its record says it lay; later attempts and
pivots start from poses the records do not keep).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import joblib
import numpy as np
from threadpoolctl import threadpool_limits

from reorient.planning.pivot import Candidate, Ranker

#: The inputs of the critic, in order: each a key of a learning record
#: (:class:`reorient.evaluation.dataset.CandidateRecord`) or derived from them
#: (:func:`column_features`).
FEATURES: tuple[str, ...] = (
    "slip",  # the grasp model is rotational slippage (1) or rigid (0)
    "size_x_m",
    "size_y_m",
    "size_z_m",
    "nominal_mass_kg",  # the object's mass without the scene's mass factor
    "initial_x_m",
    "initial_y_m",
    "base_distance_m",  # horizontal distance of the object's origin from the base
    "initial_heading_deg",
    "initial_tilt_deg",
    "initial_height_m",
    "initial_gap_m",  # NaN: alone on the table
    "axis_radial_cos",  # the upright axis against the radial direction (cos, sin of the angle)
    "axis_radial_sin",
    "edge_beyond_m",  # the edge's distance from the base less the object's (> 0: beyond it)
    "theta_deg",
    "edge_distance_m",
    "rolling",
    "rank",
    "closing_sign",
    "width_m",
    "height_m",
    "pitch_deg",
    "lever_m",
    "grasp_distance_m",
    "reach_nodes",  # the closed form's depth inside the arm's reach along the pivot
    "clearance_m",  # the open fingers' clearance to the nearest neighbour (NaN: none)
    "grid",  # considered by the grid search's pass (1) or the local one (0)
)
#: The verdicts the ``plans`` head does not learn from: a grasp the closed form ruled out (never
#: tried, and free to rule out) and a slow rigid pivot left unfinished (neither planned nor not).
UNLABELLED_VERDICTS = ("screened", "not_finished")


def _axis_radial(heading_deg: Any, x: Any, y: Any) -> Any:
    """The angle of the upright axis's heading from the radial direction of the object [rad]
    (0: pointing away from the base)."""
    return np.radians(heading_deg) - np.arctan2(y, x)


#: The record keys :func:`column_features` reads that hold text, not numbers.
_TEXT_KEYS = ("mode", "search")


def feature_matrix(rows: Sequence[Mapping[str, Any]]) -> np.ndarray:
    """The (n, len(FEATURES)) inputs of ``rows``: learning records, or a plan's context merged
    with a :class:`Candidate`'s fields (:meth:`Critic.ranker`); :func:`column_features` of their
    columns (a missing or null value: NaN)."""
    keys = {*_TEXT_KEYS, "mass_kg", "rand_mass_scale", "initial_heading_deg", *FEATURES}
    cols = {
        k: np.array([r.get(k, "") for r in rows], dtype=str)
        if k in _TEXT_KEYS
        else np.array([np.nan if r.get(k) is None else r[k] for r in rows], dtype=float)
        for k in keys
    }
    return column_features(cols, np.ones(len(rows), dtype=bool))


@dataclass
class Head:
    """One of the critic's classifiers (fitted by
    :func:`reorient.evaluation.critic_report.fit_head`), or the constant rate of its labels when
    they hold one class only (or none: 0.5). Predicting needs no import of its library: the
    unpickled model brings its own."""

    model: Any = None
    rate: float = 0.5
    n: int = 0  # training examples
    positives: int = 0

    def predict(self, X: np.ndarray) -> np.ndarray:
        """The predicted chance of the positive class for each row of ``X``, in this thread: a
        plan scores a few dozen candidates, for which the classifier's OpenMP threads cost far
        more than they save (7 ms a tree against 0.1 ms, beside two busy worker processes)."""
        if self.model is None:
            return np.full(len(X), self.rate)
        with threadpool_limits(limits=1, user_api="openmp"):
            return self.model.predict_proba(X)[:, 1]


def plan_labels(cols: Mapping[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """The ``plans`` head's examples among record columns: a mask (first attempt, first pivot,
    a verdict not in :data:`UNLABELLED_VERDICTS`) and, for those, whether the candidate planned."""
    first = (cols["attempt"] == 1) & (cols["pivot"] == 0)
    mask = first & ~np.isin(cols["verdict"], UNLABELLED_VERDICTS)
    return mask, cols["verdict"][mask] == "feasible"


def success_labels(cols: Mapping[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """The ``succeeds`` head's examples: the executed candidates of first attempts at a first
    pivot, and whether their object stood up."""
    mask = cols["executed"] & (cols["attempt"] == 1) & (cols["pivot"] == 0)
    return mask, np.nan_to_num(cols["success"][mask]).astype(bool)


def column_features(cols: Mapping[str, np.ndarray], mask: np.ndarray) -> np.ndarray:
    """The (mask.sum(), len(FEATURES)) inputs of the records of columns ``cols`` selected by
    ``mask`` (:func:`reorient.evaluation.dataset.load_columns`): each feature a record key or
    derived from them (the grasp model, the pass, the nominal mass, the distances and the axis
    against the radial direction)."""

    def column(key: str) -> np.ndarray:
        if key == "slip":
            return cols["mode"][mask] == "slip"
        if key == "grid":
            return cols["search"][mask] == "grid"
        if key == "nominal_mass_kg":
            scale = cols["rand_mass_scale"][mask].astype(float)
            return cols["mass_kg"][mask] / np.where(np.isfinite(scale) & (scale > 0), scale, 1.0)
        x, y = cols["initial_x_m"][mask], cols["initial_y_m"][mask]
        if key == "base_distance_m":
            return np.hypot(x, y)
        if key in ("axis_radial_cos", "axis_radial_sin"):
            angle = _axis_radial(cols["initial_heading_deg"][mask], x, y)
            return np.cos(angle) if key == "axis_radial_cos" else np.sin(angle)
        if key == "edge_beyond_m":
            return cols["edge_distance_m"][mask] - np.hypot(x, y)
        return cols[key][mask]

    n = int(np.count_nonzero(mask))
    return np.column_stack([np.asarray(column(k), dtype=float) for k in FEATURES]).reshape(
        n, len(FEATURES)
    )


@dataclass
class Critic:
    """The two heads and what they were trained on (``about``: data folders, counts, the
    command)."""

    plans: Head
    succeeds: Head
    features: tuple[str, ...] = FEATURES
    about: dict[str, Any] = field(default_factory=dict)

    def predict(self, rows: Sequence[Mapping[str, Any]]) -> tuple[np.ndarray, np.ndarray]:
        """The chance that each row plans and that it succeeds once executed."""
        X = feature_matrix(rows)
        return self.plans.predict(X), self.succeeds.predict(X)

    def scores(self, rows: Sequence[Mapping[str, Any]]) -> np.ndarray:
        """Each row's chance of planning times its chance of success: the order of trying."""
        p_plan, p_success = self.predict(rows)
        return p_plan * p_success

    def ranker(self, context: Mapping[str, Any]) -> Ranker:
        """Scores for a plan's candidates: ``context`` holds what is known of the object as it
        is planned (``mode``, ``size_*_m``, ``mass_kg`` (nominal), the ``initial_*`` keys of
        where it lies now, ``initial_gap_m``), merged with each candidate's fields."""

        def rank(cands: Sequence[Candidate]) -> np.ndarray:
            return self.scores([{**context, **asdict(c)} for c in cands])

        return rank

    def save(self, path: str | Path) -> Path:
        """Write the critic with joblib (compressed); returns the path."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        joblib.dump(self, path, compress=3)
        return path


def load_critic(path: str | Path) -> Critic:
    """A critic written by :meth:`Critic.save` (``python -m reorient train``, which fits it:
    :func:`reorient.evaluation.critic_report.train_critic`).

    Raises:
        FileNotFoundError: No such file.
        ValueError: The file holds something else, or a critic of other features.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"critic file {str(path)!r} does not exist")
    critic = joblib.load(path)
    if not isinstance(critic, Critic):
        raise ValueError(f"{path} holds a {type(critic).__name__}, not a Critic")
    if tuple(critic.features) != FEATURES:
        raise ValueError(f"{path} is a critic of other features; train it again")
    return critic


__all__ = [
    "FEATURES",
    "UNLABELLED_VERDICTS",
    "Critic",
    "Head",
    "column_features",
    "feature_matrix",
    "load_critic",
    "plan_labels",
    "success_labels",
]
