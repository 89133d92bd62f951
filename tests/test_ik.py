"""Tests of the tcp IK: round trips, early rejection, paths, seeds and input checks."""

import time

import numpy as np
import pytest

from reorient.planning.ik import (
    IKResult,
    PandaIK,
    PathIKResult,
    seeds_toward,
)
from reorient.sim.panda import HOME_Q


@pytest.fixture(scope="session")
def ik() -> PandaIK:
    """The IK model, compiled once."""
    return PandaIK()


def _rotation_angle(R: np.ndarray) -> float:
    return float(np.arccos(np.clip(0.5 * (np.trace(R) - 1.0), -1.0, 1.0)))


def test_fk_then_solve_recovers_the_pose(ik, rng):
    for _ in range(20):
        q = rng.uniform(ik.lower + 0.2, ik.upper - 0.2)
        X_WG = ik.fk(q)
        res = ik.solve(X_WG, q + rng.normal(0.0, 0.1, 7))
        assert isinstance(res, IKResult) and res.success, res
        X = ik.fk(res.q)
        assert np.linalg.norm(X[:3, 3] - X_WG[:3, 3]) <= ik.pos_tol
        assert _rotation_angle(X_WG[:3, :3].T @ X[:3, :3]) <= ik.rot_tol
        assert np.all(res.q >= ik.lower) and np.all(res.q <= ik.upper)
        assert res.iterations < 20


def test_far_target_is_rejected_without_iterating(ik):
    X_WG = ik.fk(HOME_Q)
    X_WG[:3, 3] = [2.0, 0.0, 0.3]
    t0 = time.perf_counter()
    res = ik.solve(X_WG, HOME_Q)
    assert time.perf_counter() - t0 < 0.01
    assert not res.success and res.iterations == 0 and res.position_error > 1.0


def test_unreachable_target_inside_the_reach_sphere_stops_early(ik):
    # Fingers pointing up at the table top, 0.85 m out: within the reach sphere, not reachable.
    X_WG = np.eye(4)
    X_WG[:3, 3] = [0.85, 0.0, 0.02]
    res = ik.solve(X_WG, HOME_Q)
    assert not res.success
    assert res.iterations < ik.max_iters


def test_solve_path_straight_down_is_continuous(ik):
    X0 = ik.fk(HOME_Q)
    path = np.repeat(X0[None], 40, axis=0)
    path[:, 2, 3] = np.linspace(X0[2, 3], X0[2, 3] - 0.3, 40)
    res = ik.solve_path(path, HOME_Q)
    assert isinstance(res, PathIKResult)
    assert res.success and res.failure_index is None and res.reason == ""
    assert res.q.shape == (40, 7)
    assert np.max(np.abs(np.diff(res.q, axis=0))) < 0.05
    assert np.all(res.position_error <= ik.pos_tol) and np.all(res.rotation_error <= ik.rot_tol)
    assert np.all(res.manipulability > 0.01)


def test_solve_path_reports_the_first_failing_waypoint(ik):
    X0 = ik.fk(HOME_Q)
    path = np.repeat(X0[None], 30, axis=0)
    path[:, 0, 3] = np.linspace(X0[0, 3], X0[0, 3] + 0.9, 30)  # out of reach
    res = ik.solve_path(path, HOME_Q)
    assert not res.success and res.failure_index is not None and 0 < res.failure_index < 30
    assert res.reason.startswith("ik: ")
    assert np.all(np.isnan(res.q[res.failure_index + 1 :]))
    assert np.all(np.isfinite(res.q[: res.failure_index]))


def test_stretched_arm_has_low_manipulability(ik):
    stretched = np.array([0.0, 0.0, 0.0, -0.0698, 0.0, 0.0, 0.0])
    assert ik.manipulability(stretched) < 0.2 * ik.manipulability(HOME_Q)


def test_seeds_aim_joint_one_at_the_point_and_find_a_grasp(ik):
    p_W = np.array([0.3, -0.45, 0.05])
    seeds = seeds_toward(p_W, ik.lower, ik.upper)
    assert len(seeds) >= 3
    for s in seeds:
        assert s.shape == (7,)
        assert s[0] == pytest.approx(np.arctan2(p_W[1], p_W[0]))
        assert np.all(s >= ik.lower) and np.all(s <= ik.upper)
    X_WG = ik.fk(HOME_Q)  # fingers down
    X_WG[:3, 3] = p_W
    res = ik.solve_with_seeds(X_WG, seeds)
    assert res.success


def test_bad_inputs_raise_clear_errors(ik):
    with pytest.raises(ValueError, match="Expected X_WG"):
        ik.solve(np.eye(3), HOME_Q)
    with pytest.raises(ValueError, match="7 finite arm joint positions"):
        ik.solve(np.eye(4), HOME_Q[:6])
    with pytest.raises(ValueError, match="X_WG_path of shape"):
        ik.solve_path(np.eye(4), HOME_Q)
    with pytest.raises(ValueError, match="shape \\(3,\\)"):
        seeds_toward([0.1, 0.2], ik.lower, ik.upper)
    with pytest.raises(ValueError, match="pos_tol"):
        PandaIK(pos_tol=0.0)


def test_path_manipulability_afterwards_is_the_same(ik):
    X0 = ik.fk(HOME_Q)
    path = np.repeat(X0[None], 30, axis=0)
    path[:, 0, 3] = np.linspace(X0[0, 3], X0[0, 3] + 0.9, 30)  # fails part way
    for p in (path[:8], path):
        full = ik.solve_path(p, HOME_Q)
        lean = ik.solve_path(p, HOME_Q, manipulability=False)
        assert np.all(np.isnan(lean.manipulability))
        later = ik.path_manipulability(lean)
        for name in ("q", "position_error", "rotation_error", "manipulability"):
            assert np.array_equal(getattr(later, name), getattr(full, name), equal_nan=True)
        assert (later.success, later.failure_index, later.reason) == (
            full.success,
            full.failure_index,
            full.reason,
        )


def test_non_finite_path_is_refused(ik):
    path = np.repeat(ik.fk(HOME_Q)[None], 5, axis=0)
    path[3, 0, 3] = np.nan
    with pytest.raises(ValueError, match="waypoint 3 is not"):
        ik.solve_path(path, HOME_Q)


def test_seeds_skip_a_start_at_a_joint_limit(ik, monkeypatch):
    """A start within ``limit_margin`` of a limit fails the path at waypoint 0, so the next seed's
    solution is taken when it is clear of the limits; with none clear, the first success."""
    at_limit = HOME_Q.copy()
    at_limit[0] = ik.upper[0] - 0.5 * ik.limit_margin
    clear = HOME_Q.copy()
    answers = iter([IKResult(at_limit, True, 0.0, 0.0, 1), IKResult(clear, True, 0.0, 0.0, 1)])
    monkeypatch.setattr(ik, "solve", lambda X, seed: next(answers))
    assert not ik.clear_of_limits(at_limit) and ik.clear_of_limits(clear)
    np.testing.assert_array_equal(ik.solve_with_seeds(np.eye(4), [HOME_Q, HOME_Q]).q, clear)
    answers = iter([IKResult(at_limit, True, 0.0, 0.0, 1), IKResult(at_limit, True, 0.0, 0.0, 1)])
    np.testing.assert_array_equal(ik.solve_with_seeds(np.eye(4), [HOME_Q, HOME_Q]).q, at_limit)


def test_branches_are_distinct_and_lazy(ik, monkeypatch):
    """One solution per arm branch, in seed order: a repeat of a branch (within the joint-jump
    limit) and a solution at a joint limit are skipped, and no seed is solved before its branch
    is asked for; with no clear solution, one result (the least error)."""
    at_limit = HOME_Q.copy()
    at_limit[0] = ik.upper[0] - 0.5 * ik.limit_margin
    near = HOME_Q + 0.5 * ik.max_joint_jump
    other = HOME_Q.copy()
    other[3] += 3.0 * ik.max_joint_jump
    answers = [IKResult(q, True, 0.0, 0.0, 1) for q in (at_limit, HOME_Q, near, other)]
    solved = []

    def solve(X, seed):
        solved.append(seed)
        return answers[len(solved) - 1]

    monkeypatch.setattr(ik, "solve", solve)
    branches = ik.solve_branches(np.eye(4), [HOME_Q] * 4)
    np.testing.assert_array_equal(next(branches).q, HOME_Q)
    assert len(solved) == 2  # lazily: the first clear solution, nothing more
    assert [r.q.tolist() for r in branches] == [other.tolist()]
    solved.clear()
    answers = [IKResult(HOME_Q, False, e, 0.0, 9) for e in (0.03, 0.01, 0.02)]
    (only,) = ik.solve_branches(np.eye(4), [HOME_Q] * 3)
    assert not only.success and only.position_error == 0.01


def test_an_unknown_path_search_is_refused_with_the_choices():
    with pytest.raises(ValueError, match="valid: \\('local', 'grid'\\)"):
        PandaIK(path_search="global")


def test_the_assembled_step_is_minks_bit_for_bit(ik, rng):
    """DiffIKStep takes the step mink.solve_ik and integrate_inplace take, to the last bit, from
    random configurations toward random targets and postures (joint limits active included)."""
    import mink

    from reorient.planning import diffik

    if not diffik.AVAILABLE:
        pytest.skip("this mink has no compiled SE(3) operations")
    ref = PandaIK(mink_step=True)
    cfg, step = ref.configuration, ik._step
    for _ in range(100):
        q = ref._full_q(rng.uniform(ik.lower, ik.upper))
        posture = ref._full_q(rng.uniform(ik.lower, ik.upper))
        X = ik.fk(rng.uniform(ik.lower, ik.upper))
        cfg.update(q)
        ref.posture_task.set_target(posture)
        ref.frame_task.set_target(mink.SE3.from_matrix(X))
        v = mink.solve_ik(
            cfg,
            [ref.frame_task, ref.posture_task],
            dt=1.0,
            solver="daqp",
            limits=ref.limits,
            constraints=ref.constraints,
        )
        cfg.integrate_inplace(v, 1.0)
        step.kinematics(q)
        assert np.array_equal(step.step(mink.SE3.from_matrix(X).wxyz_xyz, posture), cfg.q)


def test_solves_and_paths_equal_those_through_mink(ik, rng):
    ref = PandaIK(mink_step=True)
    for _ in range(20):
        q = rng.uniform(ik.lower, ik.upper)
        X, seed = ik.fk(q), q + rng.normal(0.0, 0.3, 7)
        a, b = ik.solve(X, seed), ref.solve(X, seed)
        assert np.array_equal(a.q, b.q) and a.iterations == b.iterations
        assert (a.position_error, a.rotation_error) == (b.position_error, b.rotation_error)
    X0 = ik.fk(HOME_Q)
    path = np.repeat(X0[None], 30, axis=0)
    path[:, 2, 3] -= np.linspace(0.0, 0.3, 30)
    a, b = ik.solve_path(path, HOME_Q), ref.solve_path(path, HOME_Q)
    assert a.success and np.array_equal(a.q, b.q)
