"""reorient: turning fallen objects upright with a Franka Panda by pivoting about an edge.

The public API, by concept (one module each):

- screw motion and ScLERP on unit dual quaternions: :mod:`reorient.screw`
- oriented boxes, pivot edges and the pivot screw: :mod:`reorient.obb`, :mod:`reorient.edges`
- objects and scenes: :mod:`reorient.objects`, :mod:`reorient.scene`, :mod:`reorient.sampling`
- grasp, IK, approach planning: :mod:`reorient.grasp`, :mod:`reorient.ik`, :mod:`reorient.planning`
- pivot planning and execution: :mod:`reorient.pivot`, :mod:`reorient.execution`,
  :mod:`reorient.trial`
- metrics and evaluation: :mod:`reorient.metrics`, :mod:`reorient.evaluation`, explicit scenes
  from JSON: :mod:`reorient.scene_file`, the evaluation's figures: :mod:`reorient.plotting_eval`
- rigid grasp against rotational slippage, hand clearance: :mod:`reorient.compare`
- Rerun recordings and video: :mod:`reorient.recording`, :mod:`reorient.video`
"""

from reorient.compare import (
    Comparison,
    ModeStats,
    compare_modes,
    format_comparison,
    hand_clearance,
    paired_rows,
)
from reorient.config import smoke_test
from reorient.edges import (
    GRIPPER_MAX_OPENING,
    PivotScrew,
    RollingContact,
    candidate_edges,
    choose_pivot_edge,
    grasp_width,
    ground_edges,
    pivot_screw,
    rolling_contact,
)
from reorient.evaluation import (
    TARGETS,
    check_targets,
    evaluate,
    format_summary,
    read_rows,
    summarize,
    wilson_interval,
)
from reorient.grasp import Grasp, GraspError, grasp_candidates
from reorient.ik import IKResult, PandaIK, PathIKResult
from reorient.metrics import FAILURE_REASONS, TrialMetrics, judge, seed_score, tilt_deg
from reorient.obb import OrientedBox
from reorient.objects import OBJECT_KINDS, ObjectSpec
from reorient.pivot import PIVOT_MODES, PivotPlan, PlanningFailure, object_box, plan_pivot
from reorient.planning import CollisionChecker, JointTrajectory, plan_rrtconnect, time_parameterize
from reorient.recording import RolloutRecorder, verify_recording
from reorient.sampling import PlacedObject, sample_scene, scene_rng
from reorient.scene import TABLE_Z, Scene, build_scene, resting_pose_on_table, settle
from reorient.scene_file import SceneFileError, load_scene_file, write_scene_file
from reorient.screw import (
    TIME_SCALINGS,
    ScrewParameters,
    dual_quaternion_from_screw,
    dual_quaternion_to_pose,
    pose_to_dual_quaternion,
    sclerp,
    sclerp_path,
    screw_from_dual_quaternion,
    screw_path,
    time_scaling,
)
from reorient.trial import ObjectResult, SceneResult, run_scene

__all__ = [
    "FAILURE_REASONS",
    "GRIPPER_MAX_OPENING",
    "OBJECT_KINDS",
    "PIVOT_MODES",
    "TABLE_Z",
    "TARGETS",
    "TIME_SCALINGS",
    "CollisionChecker",
    "Comparison",
    "Grasp",
    "GraspError",
    "IKResult",
    "JointTrajectory",
    "ModeStats",
    "ObjectResult",
    "ObjectSpec",
    "OrientedBox",
    "PandaIK",
    "PathIKResult",
    "PivotPlan",
    "PivotScrew",
    "PlacedObject",
    "PlanningFailure",
    "RollingContact",
    "RolloutRecorder",
    "Scene",
    "SceneFileError",
    "SceneResult",
    "ScrewParameters",
    "TrialMetrics",
    "build_scene",
    "candidate_edges",
    "check_targets",
    "choose_pivot_edge",
    "compare_modes",
    "dual_quaternion_from_screw",
    "dual_quaternion_to_pose",
    "evaluate",
    "format_comparison",
    "format_summary",
    "grasp_candidates",
    "grasp_width",
    "ground_edges",
    "hand_clearance",
    "judge",
    "load_scene_file",
    "object_box",
    "paired_rows",
    "pivot_screw",
    "plan_pivot",
    "plan_rrtconnect",
    "pose_to_dual_quaternion",
    "read_rows",
    "resting_pose_on_table",
    "rolling_contact",
    "run_scene",
    "sample_scene",
    "scene_rng",
    "sclerp",
    "sclerp_path",
    "screw_from_dual_quaternion",
    "screw_path",
    "seed_score",
    "settle",
    "smoke_test",
    "summarize",
    "tilt_deg",
    "time_parameterize",
    "time_scaling",
    "verify_recording",
    "wilson_interval",
    "write_scene_file",
]
