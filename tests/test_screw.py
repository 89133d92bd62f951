"""Property tests for reorient.geometry.screw: dual quaternions, screw parameters, ScLERP."""

from __future__ import annotations

import numpy as np
import pytest
from pytransform3d.transformations import random_transform

from reorient.geometry.screw import (
    TIME_SCALINGS,
    ScrewParameters,
    dual_quaternion_from_screw,
    dual_quaternion_to_pose,
    dual_quaternions_to_poses,
    pose_to_dual_quaternion,
    sclerp,
    sclerp_path,
    screw_from_dual_quaternion,
    screw_path,
    time_scaling,
    time_scaling_derivative,
    transform_points,
)

SEEDS = [0, 1, 2, 3, 4]


def random_screw(rng: np.random.Generator) -> ScrewParameters:
    """A screw with theta in (0.1, 3.0) rad, so the extracted parameters are unique."""
    return ScrewParameters.from_axis_point(
        rng.normal(size=3), rng.uniform(-1, 1, size=3), rng.uniform(0.1, 3.0), rng.uniform(-1, 1)
    )


def assert_same_pose_dq(dq1: np.ndarray, dq2: np.ndarray, atol: float = 1e-9) -> None:
    """dq and -dq are the same pose."""
    assert np.allclose(dq1, dq2, atol=atol) or np.allclose(dq1, -dq2, atol=atol)


def assert_same_screw(a: ScrewParameters, b: ScrewParameters, atol: float = 1e-9) -> None:
    np.testing.assert_allclose([a.theta, a.d], [b.theta, b.d], atol=atol)
    np.testing.assert_allclose(a.u, b.u, atol=atol)
    np.testing.assert_allclose(a.m, b.m, atol=atol)


def closed_form(screw: ScrewParameters) -> np.ndarray:
    """The study's formula for D_T, written out independently of pytransform3d."""
    c, s, h = np.cos(screw.theta / 2), np.sin(screw.theta / 2), screw.d / 2
    return np.r_[c, s * screw.u, -h * s, h * c * screw.u + s * screw.m]


@pytest.mark.parametrize("seed", SEEDS)
def test_dual_quaternion_from_screw_matches_closed_form(seed: int) -> None:
    screw = random_screw(np.random.default_rng(seed))
    np.testing.assert_allclose(dual_quaternion_from_screw(screw), closed_form(screw), atol=1e-12)


def test_pure_translation_closed_form_and_round_trip() -> None:
    screw = ScrewParameters(0.0, 0.3, np.array([0.0, 0.6, 0.8]), np.zeros(3))
    dq = dual_quaternion_from_screw(screw)
    np.testing.assert_allclose(dq, closed_form(screw), atol=1e-12)
    np.testing.assert_allclose(dual_quaternion_to_pose(dq)[:3, 3], [0.0, 0.18, 0.24])
    assert_same_screw(screw_from_dual_quaternion(dq), screw)
    assert screw.pitch == np.inf
    identity = screw_from_dual_quaternion(np.r_[1.0, np.zeros(7)])
    assert identity.theta == 0.0 and identity.d == 0.0


@pytest.mark.parametrize("seed", SEEDS)
def test_screw_dual_quaternion_round_trip(seed: int) -> None:
    screw = random_screw(np.random.default_rng(seed))
    dq = dual_quaternion_from_screw(screw)
    back = screw_from_dual_quaternion(dq)
    assert_same_screw(back, screw)
    assert_same_screw(screw_from_dual_quaternion(-dq), screw)  # -dq is the same screw
    np.testing.assert_allclose(back.point, screw.point, atol=1e-9)
    assert abs(back.point @ back.u) < 1e-9  # closest point to the origin


def test_negative_angle_is_the_same_screw_flipped() -> None:
    screw = ScrewParameters.from_axis_point([0, 0, 1], [1, 2, 0], -0.7, 0.2)
    back = screw_from_dual_quaternion(dual_quaternion_from_screw(screw))
    assert back.theta == pytest.approx(0.7)
    assert back.is_close(screw) and not back.is_close(screw.scaled(0.5))


@pytest.mark.parametrize("seed", SEEDS)
def test_pose_dual_quaternion_round_trip(seed: int) -> None:
    rng = np.random.default_rng(seed)
    X = random_transform(rng)
    dq = pose_to_dual_quaternion(X)
    np.testing.assert_allclose(dual_quaternion_to_pose(dq), X, atol=1e-12)
    np.testing.assert_allclose(dual_quaternion_to_pose(-dq), X, atol=1e-12)
    p = rng.normal(size=(5, 3))
    np.testing.assert_allclose(transform_points(X, p), (X[:3, :3] @ p.T).T + X[:3, 3])


@pytest.mark.parametrize("seed", SEEDS)
def test_sclerp_endpoints(seed: int) -> None:
    rng = np.random.default_rng(seed)
    d1, d2 = (pose_to_dual_quaternion(random_transform(rng)) for _ in range(2))
    assert_same_pose_dq(sclerp(d1, d2, 0.0), d1)
    assert_same_pose_dq(sclerp(d1, d2, 1.0), d2)
    path = sclerp_path(d1, d2, 7, timing="cubic")
    assert path.shape == (7, 8)
    assert_same_pose_dq(path[0], d1)
    assert_same_pose_dq(path[-1], d2)


@pytest.mark.parametrize("seed", SEEDS)
def test_screw_is_constant_along_sclerp_path(seed: int) -> None:
    rng = np.random.default_rng(seed)
    d1 = pose_to_dual_quaternion(random_transform(rng))
    d2 = pose_to_dual_quaternion(random_transform(rng))
    d12 = screw_from_dual_quaternion(_relative(d1, d2))
    for s in np.linspace(0.1, 1.0, 6):
        rel = screw_from_dual_quaternion(_relative(d1, sclerp(d1, d2, float(s))))
        assert_same_screw(rel, d12.scaled(float(s)), atol=1e-8)


def _relative(d1: np.ndarray, d2: np.ndarray) -> np.ndarray:
    """D_1^* D_2 through poses, so the test does not reuse the implementation's algebra."""
    return pose_to_dual_quaternion(
        np.linalg.inv(dual_quaternion_to_pose(d1)) @ dual_quaternion_to_pose(d2)
    )


@pytest.mark.parametrize("seed", SEEDS)
def test_sign_ambiguity(seed: int) -> None:
    rng = np.random.default_rng(seed)
    d1, d2 = (pose_to_dual_quaternion(random_transform(rng)) for _ in range(2))
    for a, b in [(d1, -d2), (-d1, d2), (-d1, -d2)]:
        for p, q in zip(sclerp_path(d1, d2, 5), sclerp_path(a, b, 5), strict=True):
            np.testing.assert_allclose(
                dual_quaternion_to_pose(p), dual_quaternion_to_pose(q), atol=1e-9
            )


def test_rotation_about_an_edge_keeps_the_edge_fixed() -> None:
    a, b = np.array([0.4, 0.2, 0.0]), np.array([0.4, -0.1, 0.0])  # bottom edge of a box, -x side
    screw = ScrewParameters.from_axis_point(b - a, a, np.pi / 2)
    X_WO = np.eye(4)
    X_WO[:3, 3] = [0.5, 0.05, 0.1]  # box centre, 0.2 m cube on the table
    edge = a + np.linspace(0, 1, 5)[:, None] * (b - a)
    edge_O = transform_points(np.linalg.inv(X_WO), edge)
    poses = screw_path(X_WO, screw, 9, timing="quintic")
    for X in poses:
        np.testing.assert_allclose(transform_points(X, edge_O), edge, atol=1e-12)
        corners = transform_points(X, np.array(np.meshgrid(*[[-0.1, 0.1]] * 3)).reshape(3, -1).T)
        assert corners[:, 2].min() > -1e-12  # the box tips over the edge, never into the table
    # the top face centre swings by 90 degrees about the edge, from above the box to its -x side
    top = transform_points(poses[-1], [0.0, 0.0, 0.1])
    np.testing.assert_allclose(top, [0.2, 0.05, 0.1], atol=1e-12)


@pytest.mark.parametrize("seed", SEEDS)
def test_screw_path_matches_sclerp_path(seed: int) -> None:
    rng = np.random.default_rng(seed)
    X_start, screw = random_transform(rng), random_screw(rng)
    poses = screw_path(X_start, screw, 6, timing="cubic")
    X_end = dual_quaternion_to_pose(dual_quaternion_from_screw(screw)) @ X_start
    dqs = sclerp_path(pose_to_dual_quaternion(X_start), pose_to_dual_quaternion(X_end), 6, "cubic")
    assert poses.shape == (6, 4, 4)
    np.testing.assert_allclose(poses, [dual_quaternion_to_pose(dq) for dq in dqs], atol=1e-9)
    np.testing.assert_allclose(poses[0], X_start, atol=1e-12)


@pytest.mark.parametrize("kind", TIME_SCALINGS)
def test_time_scaling_profiles(kind: str) -> None:
    tau = np.linspace(0.0, 1.0, 201)
    s, ds = time_scaling(tau, kind), time_scaling_derivative(tau, kind)
    assert s[0] == 0.0 and s[-1] == 1.0
    assert np.all(np.diff(s) > 0.0) and np.all(ds >= 0.0)
    np.testing.assert_allclose(np.gradient(s, tau)[1:-1], ds[1:-1], atol=1e-3)
    if kind != "linear":
        np.testing.assert_allclose(ds[[0, -1]], 0.0, atol=1e-15)
    assert time_scaling(0.5, kind) == pytest.approx(0.5)


def test_errors() -> None:
    with pytest.raises(ValueError, match="valid choices: linear, cubic, quintic"):
        time_scaling(0.5, "septic")
    with pytest.raises(ValueError, match=r"s in \[0, 1\]"):
        time_scaling([0.0, 1.2], "cubic")
    with pytest.raises(ValueError, match="Expected unit dual quaternion"):
        screw_from_dual_quaternion(2.0 * np.r_[1.0, np.zeros(7)])
    with pytest.raises(ValueError, match="Expected unit dual quaternion"):
        dual_quaternion_to_pose(np.r_[1.0, np.zeros(3), 0.5, 0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="Expected a unit axis u"):
        ScrewParameters(1.0, 0.0, np.array([0.0, 0.0, 2.0]), np.zeros(3))
    with pytest.raises(ValueError, match="orthogonal to u"):
        ScrewParameters(1.0, 0.0, np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.0, 1.0]))
    with pytest.raises(ValueError, match="non-zero axis"):
        ScrewParameters.from_axis_point(np.zeros(3), np.zeros(3), 1.0)
    with pytest.raises(ValueError, match="n >= 2"):
        sclerp_path(np.r_[1.0, np.zeros(7)], np.r_[1.0, np.zeros(7)], 1)


@pytest.mark.parametrize("seed", SEEDS)
def test_batched_path_is_sclerp_point_by_point(seed: int) -> None:
    """sclerp_path and dual_quaternions_to_poses agree with sclerp and dual_quaternion_to_pose."""
    rng = np.random.default_rng(seed)
    X1 = random_transform(rng)
    shifted = X1.copy()
    shifted[:3, 3] += rng.normal(size=3)
    for X2 in (random_transform(rng), shifted, X1):  # a screw, a pure translation, no motion
        d1, d2 = pose_to_dual_quaternion(X1), pose_to_dual_quaternion(X2)
        for timing in TIME_SCALINGS:
            path = sclerp_path(d1, d2, 17, timing)
            s = time_scaling(np.linspace(0.0, 1.0, 17), timing)
            expected = np.array([sclerp(d1, d2, float(si)) for si in s])
            np.testing.assert_allclose(path, expected, atol=1e-12)
            poses = dual_quaternions_to_poses(path)
            np.testing.assert_allclose(
                poses, [dual_quaternion_to_pose(dq) for dq in path], atol=1e-12
            )


def test_batched_poses_refuse_a_non_unit_dual_quaternion() -> None:
    good, bad = np.r_[1.0, np.zeros(7)], np.r_[1.0, np.zeros(3), 0.5, 0.0, 0.0, 0.0]
    with pytest.raises(ValueError, match="Expected unit dual quaternion"):
        dual_quaternions_to_poses(np.array([good, bad]))
    with pytest.raises(ValueError, match=r"shape \(n, 8\)"):
        dual_quaternions_to_poses(good)


def test_batch_conversion_rejects_the_first_non_unit_row():
    dq = np.tile(pose_to_dual_quaternion(np.eye(4)), (5, 1))
    assert dual_quaternions_to_poses(dq).shape == (5, 4, 4)
    dq[3, 4] = 1e-3  # p . q != 0
    with pytest.raises(ValueError, match="Expected unit dual quaternion"):
        dual_quaternions_to_poses(dq)
    dq[3, 4], dq[2, :4] = 0.0, 1.01 * dq[2, :4]  # |p| != 1
    with pytest.raises(ValueError, match=r"got \[1\.01"):
        dual_quaternions_to_poses(dq)
