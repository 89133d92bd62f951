"""The trials.jsonl row is defined once (TrialRow) and built in one place (trial_row)."""

import numpy as np
import pytest

from reorient.rollout.attempt import add_pivot_stats
from reorient.rollout.judge import TrialMetrics
from reorient.rollout.results import ObjectResult
from reorient.rollout.rows import PIVOT_KEYS, ROW_KEYS, TrialRow, trial_row

METRICS = TrialMetrics(
    success=False, failure="ik", tilt_deg=90.0, position_error_m=0.0, yaw_error_deg=float("nan"),
    seed_score=50.0, lowest_point_m=0.0, speed_m_s=0.0, angular_speed_rad_s=0.0,
)  # fmt: skip
INITIAL = {"initial_x_m": 0.5, "initial_y_m": 0.1, "initial_heading_deg": 30.0,
           "initial_tilt_deg": 90.0, "initial_height_m": 0.05, "initial_gap_m": 0.01}  # fmt: skip


def _result(**extras):
    res = ObjectResult(0, "cuboid", "cuboid 0.050x0.060x0.160", "rigid", np.eye(4), METRICS)
    res.extras.update(INITIAL, **extras)
    return res


def test_row_has_the_schema_keys_in_order_and_json_values():
    row = trial_row(_result(), scene=3, seed=7, scene_wall_s=1.23456)
    required = [k for k in ROW_KEYS if k not in PIVOT_KEYS]
    assert list(row) == required  # no pivot executed: no pivot keys
    assert row["scene"] == 3 and row["seed"] == 7 and row["scene_wall_s"] == 1.2346
    assert row["yaw_error_deg"] is None  # non-finite values are stored as null
    assert row["theta_deg"] is None and row["edge"] == -1


def test_schema_lists_units_and_pivot_keys():
    assert set(PIVOT_KEYS) == set(TrialRow.__optional_keys__)
    assert {"hand_clearance_m", "edge_slide_m", "wrist_rotation_deg"} <= set(PIVOT_KEYS)
    assert all(k in ROW_KEYS for k in INITIAL)


def test_row_refuses_unknown_extras_and_unjudged_objects():
    with pytest.raises(ValueError, match="not TrialRow keys"):
        trial_row(_result(speed_of_light=3e8), 0, 0, 0.0)
    res = _result()
    res.metrics = None
    with pytest.raises(ValueError, match="has not been judged"):
        trial_row(res, 0, 0, 0.0)


def test_a_longer_plan_keeps_each_pivots_drift_and_the_worst_of_any():
    extras: dict = {}
    keys = ("grasp_drift_m", "grasp_turn_deg", "edge_slide_m", "min_tcp_height_m",
            "manipulability_min", "wrist_rotation_deg", "joint_travel_deg", "hand_clearance_m",
            "hand_clearance_end_m")  # fmt: skip
    first = dict(zip(keys, (0.004, 2.0, 0.001, 0.05, 0.02, 30.0, 100.0, 0.01, 0.03), strict=True))
    second = dict(zip(keys, (0.001, 5.0, 0.003, 0.07, 0.01, 10.0, 50.0, 0.02, 0.04), strict=True))
    add_pivot_stats(extras, first)
    assert extras == {**first, "pivot_drift_m": [0.004]}
    add_pivot_stats(extras, second)
    assert extras["pivot_drift_m"] == [0.004, 0.001]  # the first pivot's drift is not lost
    assert extras["grasp_drift_m"] == 0.004 and extras["grasp_turn_deg"] == 5.0
    assert extras["edge_slide_m"] == 0.003 and extras["min_tcp_height_m"] == 0.05
    assert extras["manipulability_min"] == 0.01 and extras["hand_clearance_m"] == 0.01
    assert extras["wrist_rotation_deg"] == 40.0 and extras["joint_travel_deg"] == 150.0
    assert extras["hand_clearance_end_m"] == 0.04  # the last pivot's end
    assert set(extras) <= set(PIVOT_KEYS)
