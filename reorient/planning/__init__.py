"""Planning a pivot: the grasp, IK along the screw (mink), collision-aware approach paths
(OMPL RRTConnect) and their timing (ruckig), and the pivot plan that joins them.
"""

from reorient.planning.grasp import (
    Grasp,
    GraspError,
    grasp_candidates,
    profile_points,
    sweep_clearance,
)
from reorient.planning.ik import (
    IKResult,
    PandaIK,
    PathIKResult,
    seeds_toward,
)
from reorient.planning.motion import (
    CollisionChecker,
    JointTrajectory,
    plan_rrtconnect,
    time_parameterize,
)
from reorient.planning.pivot import (
    PIVOT_MODES,
    PivotPlan,
    PlanningFailure,
    dense_trajectory,
    max_grasp_raise,
    object_path,
    pivot_duration,
    plan_pivot,
    rigid_tcp_path,
    slip_press,
    slip_tcp_path,
    straight_line,
)

__all__ = [
    "PIVOT_MODES",
    "CollisionChecker",
    "Grasp",
    "GraspError",
    "IKResult",
    "JointTrajectory",
    "PandaIK",
    "PathIKResult",
    "PivotPlan",
    "PlanningFailure",
    "dense_trajectory",
    "grasp_candidates",
    "max_grasp_raise",
    "object_path",
    "pivot_duration",
    "plan_pivot",
    "plan_rrtconnect",
    "profile_points",
    "rigid_tcp_path",
    "seeds_toward",
    "slip_press",
    "slip_tcp_path",
    "straight_line",
    "sweep_clearance",
    "time_parameterize",
]
