"""Path IK as a shortest path over the analytic IK grid (reorient.planning.path_ik)."""

from __future__ import annotations

import numpy as np
import pytest

from reorient.planning.analytic_ik import tcp_fk
from reorient.planning.ik import PandaIK
from reorient.planning.path_ik import GridPath, shortest_path, solve_path_grid
from reorient.planning.pivot import straight_line
from reorient.sim.panda import HOME_Q

LOWER, UPPER = -3.0 * np.ones(7), 3.0 * np.ones(7)


@pytest.fixture(scope="module")
def ik() -> PandaIK:
    return PandaIK()


def _layers(*rows: list[list[float]]) -> tuple[np.ndarray, np.ndarray]:
    """A layered graph of 1-D configurations (joint 1 only), NaN where a node is missing."""
    width = max(len(r) for r in rows)
    Q = np.zeros((len(rows), width, 7))
    valid = np.zeros((len(rows), width), dtype=bool)
    for i, r in enumerate(rows):
        Q[i, : len(r), 0] = r
        valid[i, : len(r)] = True
    return Q, valid


def test_the_cheapest_path_is_found_across_branches() -> None:
    # Greedy from the first node (0.0) would go to 0.1, then be stuck: the only node of the
    # last layer (1.0) is far from it; the shortest path starts on the other branch.
    Q, valid = _layers([0.0, 0.9], [0.1, 0.95], [1.0])
    path = shortest_path(Q, valid, LOWER, UPPER, max_joint_jump=0.3)
    assert path.success
    np.testing.assert_allclose(path.q[:, 0], [0.9, 0.95, 1.0])


def test_a_grid_with_no_path_names_the_first_waypoint_no_path_reaches() -> None:
    Q, valid = _layers([0.0], [0.1], [1.0])
    path = shortest_path(Q, valid, LOWER, UPPER, max_joint_jump=0.3)
    assert not path.success and path.failure_index == 2
    assert "waypoint 2 of 3 connects to waypoint 1" in path.reason
    assert np.isnan(path.q).all() and path.cost == np.inf


def test_a_waypoint_without_a_solution_is_named() -> None:
    Q, valid = _layers([0.0], [0.1], [0.2])
    valid[1] = False
    path = shortest_path(Q, valid, LOWER, UPPER, max_joint_jump=0.3)
    assert isinstance(path, GridPath) and not path.success and path.failure_index == 1
    assert "no solution within the joint limits at waypoint 1" in path.reason


def test_a_fixed_start_replaces_the_first_layer() -> None:
    Q, valid = _layers([0.0, 0.9], [0.1, 0.95], [0.2, 1.0])
    q0 = np.zeros(7)
    q0[0] = 0.05
    path = shortest_path(Q, valid, LOWER, UPPER, max_joint_jump=0.3, q_start=q0)
    np.testing.assert_allclose(path.q[:, 0], [0.05, 0.1, 0.2])


def test_a_grid_path_reproduces_every_pose(ik: PandaIK) -> None:
    X0 = tcp_fk(HOME_Q)
    X1 = X0.copy()
    X1[:3, 3] += [0.1, 0.15, -0.25]
    path = ik.solve_path_grid(straight_line(X0, X1, 30))
    assert path.success, path.reason
    assert path.position_error.max() < 1e-9 and path.rotation_error.max() < 1e-7
    assert np.abs(np.diff(path.q, axis=0)).max() <= ik.max_joint_jump
    assert np.all(np.minimum(path.q - ik.lower, ik.upper - path.q) >= ik.limit_margin)


def test_a_path_from_a_fixed_start_begins_there(ik: PandaIK) -> None:
    X0 = tcp_fk(HOME_Q)
    X1 = X0.copy()
    X1[:3, 3] += [0.0, 0.0, 0.08]
    path = ik.solve_path_grid(straight_line(X0, X1, 20), q_start=HOME_Q)
    assert path.success, path.reason
    np.testing.assert_allclose(path.q[0], HOME_Q)
    with pytest.raises(ValueError, match="q_start does not put the tcp"):
        solve_path_grid(straight_line(X1, X0, 5), ik.lower, ik.upper, 0.01, 0.3, q_start=HOME_Q)


def test_a_path_the_local_solver_misses_is_found(ik: PandaIK) -> None:
    """From the same start, the warm-started local solver loses the path part way (its residual
    grows near a wrist singularity); the shortest path over the grid gets through (the case was
    found by a seeded random search over straight 15 cm moves)."""
    q_a = np.array([-0.023, -0.234, 0.721, -0.893, -2.32, 3.424, 2.471])
    X0 = tcp_fk(q_a)
    X1 = X0.copy()
    X1[:3, 3] += [0.036, 0.144, -0.021]
    line = straight_line(X0, X1, 30)
    local = ik.solve_path(line, q_a, manipulability=False)
    grid = ik.solve_path_grid(line, q_start=q_a)
    assert not local.success and "residual" in local.reason
    assert grid.success, grid.reason
    np.testing.assert_allclose(grid.q[0], q_a)
    assert grid.position_error.max() < 1e-9


def test_a_path_out_of_reach_is_infeasible_with_its_first_waypoint(ik: PandaIK) -> None:
    X0 = tcp_fk(HOME_Q)
    X1 = X0.copy()
    X1[:3, 3] = [1.3, 0.0, 0.4]  # beyond the arm's reach
    path = ik.solve_path_grid(straight_line(X0, X1, 30, timing="linear"))
    assert not path.success and path.failure_index is not None and 0 < path.failure_index < 30
    assert f"no solution within the joint limits at waypoint {path.failure_index} of 30" in (
        path.reason
    )
    reach = np.linalg.norm(
        straight_line(X0, X1, 30, timing="linear")[:, :3, 3] - [0, 0, 0.333], axis=1
    )
    assert reach[path.failure_index] > reach[0]
    assert not ik.reachable(straight_line(X0, X1, 30, timing="linear")[path.failure_index :]).any()
    # the first waypoint without a solution, though the grid holds every third one
    assert ik.reachable(
        straight_line(X0, X1, 30, timing="linear")[path.failure_index - 1 : path.failure_index]
    ).all()
