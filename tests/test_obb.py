"""Tests for reorient.geometry.obb: numbering, validation, the explicit axis order of from_mesh."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from scipy.spatial.transform import Rotation

from reorient.geometry.obb import EDGE_INDICES, OrientedBox, match_axes
from reorient.geometry.objects import bottle_mesh as load_bottle_mesh


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20240611)


@pytest.fixture(scope="module")
def bottle_mesh() -> trimesh.Trimesh:
    return load_bottle_mesh()


def random_pose(rng: np.random.Generator) -> np.ndarray:
    X = np.eye(4)
    X[:3, :3] = Rotation.random(random_state=rng).as_matrix()
    X[:3, 3] = rng.uniform(-0.5, 0.5, 3)
    return X


def test_vertex_and_edge_numbering() -> None:
    box = OrientedBox.from_box([0.2, 0.1, 0.05], np.eye(4))
    for k, v in enumerate(box.vertices):
        bits = [(k >> i) & 1 for i in range(3)]
        np.testing.assert_allclose(v, (np.array(bits) - 0.5) * box.extents)
    assert box.edge_indices.shape == (12, 2)
    assert box.edges.shape == (12, 2, 3)
    for e, (a, b) in enumerate(EDGE_INDICES):
        assert a ^ b == 1 << box.edge_axis[e]
        d = box.edges[e, 1] - box.edges[e, 0]
        np.testing.assert_allclose(np.linalg.norm(d), box.extents[box.edge_axis[e]])
    assert len({tuple(sorted(p)) for p in EDGE_INDICES.tolist()}) == 12
    np.testing.assert_array_equal(box.edge_axis, np.repeat([0, 1, 2], 4))


def test_posed_box_geometry(rng: np.random.Generator) -> None:
    X = random_pose(rng)
    box = OrientedBox.from_box([0.3, 0.2, 0.1], X)
    np.testing.assert_allclose(box.center, X[:3, 3])
    np.testing.assert_allclose(box.vertices.mean(axis=0), X[:3, 3], atol=1e-12)
    n = box.face_normals
    np.testing.assert_allclose(n[0], X[:3, 0])
    np.testing.assert_allclose(n[1], -X[:3, 0])
    np.testing.assert_allclose(n[5], -X[:3, 2])
    for f in range(6):  # each face's 4 vertices are at half the extent along its normal
        h = (box.vertices - box.center) @ n[f]
        np.testing.assert_allclose(np.sort(h)[-4:], box.extents[f // 2] / 2)
    with pytest.raises(ValueError, match="read-only"):
        box.X_WB[0, 0] = 2.0


@pytest.mark.parametrize(
    ("X", "match"),
    [
        (np.eye(3), "4x4"),
        (np.diag([1.0, 1.0, -1.0, 1.0]), "det"),
        (np.diag([2.0, 1.0, 1.0, 1.0]), "orthonormal"),
        (np.vstack([np.eye(4)[:3], [0.0, 0.0, 1.0, 1.0]]), "last row"),
        (np.full((4, 4), np.nan), "non-finite"),
    ],
)
def test_rejects_invalid_pose(X: np.ndarray, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        OrientedBox.from_box([0.1, 0.1, 0.1], X)


@pytest.mark.parametrize("size", [[0.1, 0.0, 0.1], [0.1, -0.2, 0.1], [0.1, 0.1]])
def test_rejects_bad_extents(size: list[float]) -> None:
    with pytest.raises(ValueError, match="positive side lengths"):
        OrientedBox.from_box(size, np.eye(4))


def test_cylinder_box_is_rolled_flat(rng: np.random.Generator) -> None:
    R = Rotation.from_euler("zyx", [rng.uniform(0, 2 * np.pi), np.pi / 2, rng.uniform(0, 6)])
    X = np.eye(4)
    X[:3, :3] = R.as_matrix()
    box = OrientedBox.from_cylinder(0.03, 0.15, X)
    np.testing.assert_allclose(box.extents, [0.06, 0.06, 0.15])
    np.testing.assert_allclose(box.R_WB[:, 2], X[:3, 2])
    assert abs(box.R_WB[2, 0]) < 1e-12  # axis 0 horizontal, whatever the roll
    assert np.linalg.det(box.R_WB) == pytest.approx(1.0)


def test_from_mesh_follows_body_axes_not_trimesh_order(rng: np.random.Generator) -> None:
    mesh = trimesh.creation.box(extents=(0.03, 0.12, 0.05))  # longest side along body y
    raw = mesh.bounding_box_oriented.primitive
    assert not np.allclose(raw.extents, [0.03, 0.12, 0.05])  # trimesh sorts its sides
    X_WO = random_pose(rng)
    box = OrientedBox.from_mesh(mesh, X_WO)
    np.testing.assert_allclose(box.extents, [0.03, 0.12, 0.05], atol=1e-9)
    np.testing.assert_allclose(box.R_WB, X_WO[:3, :3], atol=1e-9)
    np.testing.assert_allclose(box.center, X_WO[:3, 3], atol=1e-9)
    assert box.points_W is not None and box.points_W.shape == (8, 3)


def test_from_mesh_rotated_mesh(rng: np.random.Generator) -> None:
    R_OM = Rotation.from_rotvec(
        np.deg2rad(25.0) * Rotation.random(random_state=rng).apply([1.0, 0.0, 0.0])
    ).as_matrix()
    T = np.eye(4)
    T[:3, :3] = R_OM
    T[:3, 3] = [0.01, -0.02, 0.005]
    mesh = trimesh.creation.box(extents=(0.2, 0.04, 0.07), transform=T)
    X_WO = random_pose(rng)
    box = OrientedBox.from_mesh(mesh, X_WO)
    np.testing.assert_allclose(box.extents, [0.2, 0.04, 0.07], atol=1e-6)
    np.testing.assert_allclose(box.R_WB, X_WO[:3, :3] @ R_OM, atol=1e-6)
    np.testing.assert_allclose(box.center, X_WO[:3, :3] @ T[:3, 3] + X_WO[:3, 3], atol=1e-6)


def test_match_axes_keeps_right_handed(rng: np.random.Generator) -> None:
    for _ in range(20):
        R = Rotation.random(random_state=rng).as_matrix()
        R_OB, perm = match_axes(R)
        assert sorted(perm.tolist()) == [0, 1, 2]
        assert np.linalg.det(R_OB) == pytest.approx(1.0)
        np.testing.assert_allclose(np.abs(R_OB), np.abs(R[:, perm]))


def test_bottle_box_cap_axis(bottle_mesh: trimesh.Trimesh) -> None:
    box = OrientedBox.from_mesh(bottle_mesh, np.eye(4))
    assert box.R_WB[2, 2] > 0.99  # axis 2 is the cap axis, +z toward the cap
    assert box.extents[2] == pytest.approx(0.191, abs=0.002)
    assert box.extents[0] > box.extents[1]
