"""Perception from simulated depth cameras: depth images to points with a documented noise model,
table removal and segmentation, and object boxes estimated from the points."""

from reorient.perception.depth import (
    DepthNoise,
    backproject,
    intrinsics,
    render_depth,
)
from reorient.perception.fit import EstimatedBox, gravity_aligned_box
from reorient.perception.register import Registration, register_mesh
from reorient.perception.segment import cluster_points, remove_table, render_labels

__all__ = [
    "DepthNoise",
    "EstimatedBox",
    "Registration",
    "backproject",
    "cluster_points",
    "gravity_aligned_box",
    "intrinsics",
    "register_mesh",
    "remove_table",
    "render_depth",
    "render_labels",
]
