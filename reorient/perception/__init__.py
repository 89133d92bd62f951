"""Perception from simulated depth cameras: depth images to points with a documented noise model,
table removal and segmentation, object boxes estimated from the points, and the beliefs (size and
pose) that the rollout plans from with ``--perception depth`` (:mod:`.perceive`)."""

from reorient.perception.depth import (
    DepthNoise,
    backproject,
    intrinsics,
    render_depth,
)
from reorient.perception.fit import EstimatedBox, gravity_aligned_box
from reorient.perception.perceive import (
    PERCEPTION_SOURCES,
    Belief,
    Perceiver,
    PerceptionConfig,
    belief,
    belief_errors,
)
from reorient.perception.register import Registration, register_mesh
from reorient.perception.segment import (
    cluster_points,
    remove_table,
    render_labels,
    split_touching,
    table_tolerance,
)

__all__ = [
    "PERCEPTION_SOURCES",
    "Belief",
    "DepthNoise",
    "EstimatedBox",
    "Perceiver",
    "PerceptionConfig",
    "Registration",
    "backproject",
    "belief",
    "belief_errors",
    "cluster_points",
    "gravity_aligned_box",
    "intrinsics",
    "register_mesh",
    "remove_table",
    "render_depth",
    "render_labels",
    "split_touching",
    "table_tolerance",
]
