"""Tests of the closed-form IK: frames, FK against MuJoCo, round trips over every branch,
agreement with frankik (He & Liu's solver in C++), limits, wrapping and input checks."""

import time

import numpy as np
import pytest

from reorient.planning.analytic_ik import (
    A4,
    A5,
    A7,
    D1,
    D3,
    D5,
    D_FLANGE,
    HAND_ANGLE,
    N_BRANCHES,
    Q4_STRAIGHT,
    X_FLANGE_TCP,
    X_TCP_FLANGE,
    AnalyticIKResult,
    flange_fk,
    joint_limits,
    q7_grid,
    solve_flange,
    solve_tcp,
    solve_tcp_paired,
    tcp_fk,
)
from reorient.planning.ik import PandaIK
from reorient.sim.panda import HOME_Q, LOOK_Q, TCP_OFFSET


@pytest.fixture(scope="module")
def ik() -> PandaIK:
    """MuJoCo's forward kinematics (and the joint limits), compiled once."""
    return PandaIK()


def _configurations(ik: PandaIK, rng: np.random.Generator, n: int) -> np.ndarray:
    return rng.uniform(ik.lower + 0.02, ik.upper - 0.02, (n, 7))


def test_flange_to_tcp_is_the_franka_hand_frame():
    c = np.cos(-np.pi / 4)
    H = np.array([[c, c, 0, 0], [-c, c, 0, 0], [0, 0, 1, 0.1034], [0, 0, 0, 1]])
    # -45 deg as the Menagerie model writes it, 3.5e-8 rad from the exact angle
    np.testing.assert_allclose(X_FLANGE_TCP, H, atol=1e-7)
    assert abs(HAND_ANGLE + np.pi / 4) < 1e-7
    R = X_FLANGE_TCP[:3, :3]
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-15)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-15)
    np.testing.assert_allclose(X_FLANGE_TCP @ X_TCP_FLANGE, np.eye(4), atol=1e-15)
    assert not X_FLANGE_TCP.flags.writeable


def test_parameters_are_the_models(ik):
    m = ik.model
    pos = {b: m.body(b).pos for b in ("link1", "link3", "link4", "link5", "link7", "hand")}
    np.testing.assert_array_equal(pos["link1"], [0, 0, D1])  # the base at the world origin
    np.testing.assert_array_equal(pos["link3"], [0, -D3, 0])
    np.testing.assert_array_equal(pos["link4"], [A4, 0, 0])
    np.testing.assert_array_equal(pos["link5"], [A5, D5, 0])
    np.testing.assert_array_equal(pos["link7"], [A7, 0, 0])
    np.testing.assert_array_equal(pos["hand"], [0, 0, D_FLANGE])
    np.testing.assert_array_equal(m.site("tcp").pos, [0, 0, TCP_OFFSET])
    w, _, _, z = m.body("hand").quat
    assert 2 * np.arctan2(z, w) == pytest.approx(HAND_ANGLE, abs=1e-15)
    lower, upper = joint_limits()
    np.testing.assert_array_equal(lower, ik.lower)
    np.testing.assert_array_equal(upper, ik.upper)


def test_tcp_fk_is_mujocos_tcp(ik, rng):
    Q = _configurations(ik, rng, 40)
    X = tcp_fk(Q)
    assert X.shape == (40, 4, 4)
    np.testing.assert_allclose(X, [ik.fk(q) for q in Q], rtol=0, atol=1e-12)
    batch = tcp_fk(Q.reshape(5, 8, 7))
    assert batch.shape == (5, 8, 4, 4)
    np.testing.assert_array_equal(batch.reshape(40, 4, 4), X)
    np.testing.assert_allclose(flange_fk(Q) @ X_FLANGE_TCP, X, atol=1e-15)


def test_solving_with_the_true_q7_recovers_the_configuration(ik, rng):
    Q = _configurations(ik, rng, 300)
    X = tcp_fk(Q)
    branch = np.empty(len(Q), dtype=int)
    for i, q in enumerate(Q):
        res = solve_tcp(X[i], q[6])
        err = np.where(res.valid[0, 0], np.abs(res.q[0, 0] - q).max(axis=-1), np.inf)
        assert err.min() < 1e-9, (i, q, err)
        branch[i] = err.argmin()
    past_straight = Q[:, 3] > Q4_STRAIGHT
    assert past_straight.sum() >= 10  # the second elbow branch is exercised
    # the convention: elbow 1 is past the straight arm, shoulder 0 has q2 >= 0
    np.testing.assert_array_equal(branch >= 4, past_straight)
    np.testing.assert_array_equal(branch % 2 == 1, Q[:, 1] < 0)


def test_every_valid_solution_reproduces_its_pose_in_mujoco(ik, rng):
    Q = _configurations(ik, rng, 8)
    X = tcp_fk(Q)
    q7 = q7_grid(36)
    res = solve_tcp(X, q7)
    assert isinstance(res, AnalyticIKResult)
    assert res.q.shape == (8, 36, N_BRANCHES, 7) and res.valid.shape == (8, 36, N_BRANCHES)
    i, j, b = np.nonzero(res.valid)
    assert len(i) > 100
    for k in range(len(i)):
        q = res.q[i[k], j[k], b[k]]
        assert q[6] == q7[j[k]]
        assert ik.clear_of_limits(q)
        X_mj = ik.fk(q)
        np.testing.assert_allclose(X_mj[:3, 3], X[i[k], :3, 3], rtol=0, atol=1e-9)
        np.testing.assert_allclose(X_mj[:3, :3], X[i[k], :3, :3], rtol=0, atol=1e-9)
    # rows out of the limits are real solutions too, only not valid
    real = np.isfinite(res.q).all(axis=-1)
    assert (real & ~res.valid).any()
    np.testing.assert_allclose(tcp_fk(res.q[real]), X[np.nonzero(real)[0]], atol=1e-9)
    np.testing.assert_array_equal(np.isnan(res.q).any(axis=-1), np.isnan(res.q).all(axis=-1))


def test_valid_solutions_are_frankiks(ik, rng):
    frankik = pytest.importorskip("frankik")
    Q = _configurations(ik, rng, 30)
    q7 = q7_grid(12)
    X_WF = flange_fk(Q)
    res = solve_tcp(tcp_fk(Q), q7)
    np.testing.assert_allclose(solve_flange(X_WF, q7).q, res.q, rtol=0, atol=1e-12)
    compared = 0
    for i in range(len(Q)):
        for j, v in enumerate(q7):
            theirs = frankik._core.ik_full(X_WF[i], Q[i], v)
            theirs = [t for t in theirs if np.isfinite(t).all() and ik.clear_of_limits(t)]
            ours = res.q[i, j, :4][res.valid[i, j, :4]]  # He & Liu's branches
            assert len(ours) == len(theirs), (i, j)
            for t in theirs:
                # frankik's 12-digit constants leave ~1e-11 in the pose, which grows toward the
                # shoulder singularity (q2 = 0; frankik sets q2 = 0 within 4.5e-3 rad of it)
                tol = 1e-9 if abs(t[1]) > 0.1 else 1e-6
                assert np.abs(ours - t).max(axis=1).min() < tol, (i, j, t)
                compared += 1
    assert compared > 200


def test_wrapping_brings_angles_into_custom_limits(ik):
    q = np.array([4.0, 0.4, 0.3, -1.8, 0.2, 1.9, 0.6])  # joint 1 beyond pi
    q_principal = q - [2 * np.pi, 0, 0, 0, 0, 0, 0]  # what atan2 gives, in the model's limits
    X = tcp_fk(q)
    lower, upper = ik.lower.copy(), ik.upper.copy()
    lower[0], upper[0] = 0.5, 5.5
    custom = solve_tcp(X, q[6], lower, upper).solutions(0)
    assert np.abs(custom - q).max(axis=1).min() < 1e-9
    assert np.all((custom[:, 0] > 0.5) & (custom[:, 0] < 5.5))
    model = solve_tcp(X, q[6]).solutions(0)
    assert np.abs(model - q_principal).max(axis=1).min() < 1e-9
    # joint 6 beyond pi (its range is -0.0175 to 3.7525) stays there, not at q6 - 2 pi
    q_principal[5] = 3.6
    sols = solve_tcp(tcp_fk(q_principal), q[6]).solutions(0)
    assert np.abs(sols - q_principal).max(axis=1).min() < 1e-9


def test_on_joint_1s_axis_q1_and_q3_share_the_turn():
    # q2 = 0: joints 1 and 3 turn about one axis, only q1 + q3 is fixed
    home = solve_tcp(tcp_fk(HOME_Q), HOME_Q[6]).solutions(0)
    assert np.abs(home - HOME_Q).max(axis=1).min() < 1e-12
    look = solve_tcp(tcp_fk(LOOK_Q), LOOK_Q[6])
    sols = look.solutions(0)
    expected = LOOK_Q + 0.5 * LOOK_Q[0] * np.array([-1, 0, 1, 0, 0, 0, 0])
    assert np.abs(sols - expected).max(axis=1).min() < 1e-12
    np.testing.assert_allclose(
        tcp_fk(sols), np.broadcast_to(tcp_fk(LOOK_Q), (len(sols), 4, 4)), atol=1e-12
    )


def test_out_of_reach_has_no_solution():
    X = np.eye(4)
    X[:3, 3] = [1.2, 0.0, 0.3]
    res = solve_tcp(X, q7_grid(10))
    assert res.q.shape == (1, 10, N_BRANCHES, 7)
    assert not res.valid.any() and np.isnan(res.q).all()
    assert res.solutions(0).shape == (0, 7)


def test_q7_grid_is_even_and_inside_the_limits(ik):
    g = q7_grid(36)
    assert g.shape == (36,)
    assert g[0] > ik.lower[6] + 0.01 and g[-1] < ik.upper[6] - 0.01
    np.testing.assert_allclose(np.diff(g), np.diff(g)[0], atol=1e-12)
    assert q7_grid(1)[0] == pytest.approx(0.0, abs=1e-12)
    lo, hi = np.full(7, -1.0), np.full(7, 1.0)
    np.testing.assert_allclose(q7_grid(2, lo, hi, margin=0.0), [-0.5, 0.5])


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: solve_tcp(np.eye(4)[:3], 0.0), r"X_WG of shape \(4, 4\) or \(n, 4, 4\)"),
        (lambda: solve_tcp(np.zeros((2, 3, 4, 4)), 0.0), r"got \(2, 3, 4, 4\)"),
        (lambda: solve_tcp(np.full((4, 4), np.nan), 0.0), "finite poses"),
        (lambda: solve_tcp(2 * np.eye(4), 0.0), "rigid transforms in X_WG"),
        (lambda: solve_tcp(np.eye(4), np.zeros((2, 2))), r"q7 .* shape \(m,\), got shape \(2, 2\)"),
        (lambda: solve_tcp(np.eye(4), 0.0, lower=np.zeros(6)), r"lower .* got shape \(6,\)"),
        (lambda: solve_tcp(np.eye(4), 0.0, limit_margin=-1.0), "non-negative limit_margin"),
        (lambda: solve_flange(np.eye(4)[None, :2], 0.0), r"X_WF .* got \(1, 2, 4\)"),
        (lambda: tcp_fk(np.zeros(6)), r"q of shape \(\.\.\., 7\), got \(6,\)"),
        (lambda: q7_grid(0), "positive integer"),
        (lambda: q7_grid(3, margin=3.0), "leaves nothing"),
    ],
)
def test_bad_inputs_raise(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_time_per_pose_against_frankik(ik, rng):
    """Prints (asserts nothing about) the time per pose, 60 poses x 36 q7 values."""
    Q = _configurations(ik, rng, 60)
    X, q7 = tcp_fk(Q), q7_grid(36)
    solve_tcp(X, q7)  # warm
    t0 = time.perf_counter()
    res = solve_tcp(X, q7)
    ours = (time.perf_counter() - t0) / len(X)
    line = f"analytic_ik.solve_tcp: {1e6 * ours:.0f} us/pose (36 q7 x 8 branches, vectorised)"
    try:
        import frankik._core as fk
    except ImportError:  # the optional test oracle
        print(line)
        return
    t0 = time.perf_counter()
    for i in range(len(X)):
        X_WF = X[i] @ X_TCP_FLANGE
        for v in q7:
            fk.ik_full(X_WF, Q[i], v)
    theirs = (time.perf_counter() - t0) / len(X)
    print(f"{line}; frankik ik_full in a Python loop: {1e6 * theirs:.0f} us/pose (4 branches)")
    assert res.valid.any()


def test_paired_solutions_are_the_diagonal_of_every_pose_with_every_q7():
    rng = np.random.default_rng(11)
    q = rng.uniform(-1.0, 1.0, (10, 7))
    q[:, 3], q[:, 5] = -1.5, 1.5
    X, q7 = tcp_fk(q), rng.uniform(-2.0, 2.0, 10)
    paired, every = solve_tcp_paired(X, q7), solve_tcp(X, q7)
    i = np.arange(10)
    np.testing.assert_allclose(paired.q[:, 0], every.q[i, i], equal_nan=True)
    assert (paired.valid[:, 0] == every.valid[i, i]).all()
    with pytest.raises(ValueError, match="one q7 per pose"):
        solve_tcp_paired(X, q7[:3])
