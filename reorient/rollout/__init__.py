"""Executing a scene in MuJoCo: the servo controller, the judge (every task tolerance and the
success test), one scene from start to finish, the ``trials.jsonl`` row, Rerun recordings and
video.
"""

from reorient.rollout.controller import (
    Controller,
    Trace,
    settle,
)
from reorient.rollout.episode import run_scene
from reorient.rollout.judge import (
    EDGE_SLIDE_DISTANCE,
    FAILURE_DESCRIPTIONS,
    FAILURE_REASONS,
    GOAL_DISTANCE,
    PLANNING_FAILURES,
    TABLE_TOL_M,
    TrialMetrics,
    disturbed,
    goal_distance_m,
    judge,
    judge_pivot,
    position_error_m,
    robot_contacts,
    rotation_error_rad,
    seed_score,
    tilt_deg,
    yaw_error_deg,
)
from reorient.rollout.order import handling_order
from reorient.rollout.progress import (
    ProgressBar,
)
from reorient.rollout.recording import (
    RolloutRecorder,
    rerun_executable,
    verify_recording,
)
from reorient.rollout.results import (
    TIMING_SPANS,
    ObjectResult,
    SceneResult,
    Spans,
    initial_pose_stats,
)
from reorient.rollout.rows import (
    PIVOT_KEYS,
    ROW_KEYS,
    TrialRow,
    trial_row,
)
from reorient.rollout.video import (
    VIDEO_FPS,
    VIDEO_SIZE,
    FrameRenderer,
    VideoRecorder,
)

__all__ = [
    "EDGE_SLIDE_DISTANCE",
    "FAILURE_DESCRIPTIONS",
    "FAILURE_REASONS",
    "GOAL_DISTANCE",
    "PIVOT_KEYS",
    "PLANNING_FAILURES",
    "ROW_KEYS",
    "TABLE_TOL_M",
    "TIMING_SPANS",
    "VIDEO_FPS",
    "VIDEO_SIZE",
    "Controller",
    "FrameRenderer",
    "ObjectResult",
    "ProgressBar",
    "RolloutRecorder",
    "SceneResult",
    "Spans",
    "Trace",
    "TrialMetrics",
    "TrialRow",
    "VideoRecorder",
    "disturbed",
    "goal_distance_m",
    "handling_order",
    "initial_pose_stats",
    "judge",
    "judge_pivot",
    "position_error_m",
    "rerun_executable",
    "robot_contacts",
    "rotation_error_rad",
    "run_scene",
    "seed_score",
    "settle",
    "tilt_deg",
    "trial_row",
    "verify_recording",
    "yaw_error_deg",
]
