"""Tests for reorient.geometry.edges: ground edges, gripper filter, pivot screws, default choice."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from reorient.geometry.edges import (
    GRASP_MARGIN,
    GRIPPER_MAX_OPENING,
    PivotScrew,
    candidate_edges,
    choose_pivot_edge,
    grasp_width,
    ground_edges,
    pivot_screw,
)
from reorient.geometry.obb import OrientedBox
from reorient.geometry.objects import bottle_mesh as load_bottle_mesh
from reorient.geometry.objects import upright_axes
from reorient.geometry.rolling import rolling_contact, rotation_about

TABLE_Z = 0.4
SIZE = np.array([0.2, 0.05, 0.04])  # cuboid: long along body x


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(7)


@pytest.fixture(scope="module")
def bottle_mesh() -> trimesh.Trimesh:
    return load_bottle_mesh()


def pose(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    X = np.eye(4)
    X[:3, :3] = R
    X[:3, 3] = p
    return X


def rot_z(yaw: float) -> np.ndarray:
    return rotation_about([0.0, 0.0, 1.0], yaw)


def lying_cuboid(rng: np.random.Generator, size: np.ndarray = SIZE) -> OrientedBox:
    """Cuboid lying flat on its body -z face at a random place and yaw."""
    xy = rng.uniform([0.3, -0.3], [0.6, 0.3])
    X = pose(rot_z(rng.uniform(-np.pi, np.pi)), np.r_[xy, TABLE_Z + size[2] / 2])
    return OrientedBox.from_box(size, X)


def moved(box: OrientedBox, screw: PivotScrew, s: float = 1.0) -> OrientedBox:
    return OrientedBox(screw.displacement(s) @ box.X_WB, box.extents)


def check_pivot(box: OrientedBox, screw: PivotScrew, up_W: np.ndarray) -> None:
    """Valid Plücker line, edge stays fixed, the object lifts and ends with up_W vertical."""
    np.testing.assert_allclose(np.linalg.norm(screw.u), 1.0)
    np.testing.assert_allclose(screw.m, np.cross(screw.point, screw.u))
    assert screw.d == 0.0 and screw.theta > 0.0
    T = screw.displacement()
    edge = box.edges[screw.edge_index]
    np.testing.assert_allclose(edge @ T[:3, :3].T + T[:3, 3], edge, atol=1e-12)
    np.testing.assert_allclose(T[:3, :3] @ up_W, [0.0, 0.0, 1.0], atol=1e-9)
    for s in np.linspace(0.0, 1.0, 11):
        after = moved(box, screw, s)
        assert np.min(after.vertices[:, 2]) >= TABLE_Z - 1e-9  # lifts, never pushes down
    assert moved(box, screw, 0.1).center[2] > box.center[2]


def test_lying_cuboid_four_ground_edges_two_candidates(rng: np.random.Generator) -> None:
    for _ in range(10):
        box = lying_cuboid(rng)
        np.testing.assert_array_equal(ground_edges(box, TABLE_Z), [0, 1, 4, 5])
        ups = upright_axes("cuboid", box.extents, box.R_WB)
        cands = candidate_edges(box, ups, TABLE_Z)
        assert [c.edge_index for c in cands] == [4, 5]  # across the long axis
        for c in cands:
            assert c.theta == pytest.approx(np.pi / 2)
            assert c.residual_tilt == pytest.approx(0.0, abs=1e-9)
            assert c.grasp_width == pytest.approx(SIZE[1])
            check_pivot(box, c, c.up_axis_W)
            after = moved(box, c)
            assert abs(after.R_WB[2, 0]) == pytest.approx(1.0)  # long axis vertical
            assert after.center[2] == pytest.approx(TABLE_Z + SIZE[0] / 2)
        # each edge raises the far end: the up axis points from the edge toward the centre
        for c in cands:
            assert (box.center - c.point) @ c.up_axis_W > 0.0


def test_tilted_box_theta_follows_measured_tilt(rng: np.random.Generator) -> None:
    for kind, size in [("cuboid", SIZE), ("cuboid", np.full(3, 0.05))]:  # a cube: any axis up
        flat = lying_cuboid(rng, size)
        lift = pivot_screw(flat, 4, upright_axes(kind, flat.extents, flat.R_WB), TABLE_Z)
        tilt = np.deg2rad(rng.uniform(10.0, 20.0))  # resting on another object's edge
        box = moved(flat, lift, tilt / lift.theta)
        np.testing.assert_array_equal(ground_edges(box, TABLE_Z), [4])
        screw = choose_pivot_edge(box, upright_axes(kind, box.extents, box.R_WB), TABLE_Z)
        assert screw.edge_index == 4
        assert screw.theta == pytest.approx(np.pi / 2 - tilt)
        np.testing.assert_allclose(screw.u, lift.u, atol=1e-12)
        check_pivot(box, screw, screw.up_axis_W)


def bottle_lying(mesh: trimesh.Trimesh, yaw: float, down_axis: int, sign: float) -> OrientedBox:
    """Bottle lying on the box face -sign * axis ``down_axis`` (0 or 1), cap horizontal."""
    ref = OrientedBox.from_mesh(mesh, np.eye(4))
    a2 = rot_z(yaw) @ [1.0, 0.0, 0.0]
    cols = np.zeros((3, 3))
    cols[:, 2] = a2
    cols[:, down_axis] = [0.0, 0.0, sign]
    other = 1 - down_axis
    cols[:, other] = np.cross(cols[:, (other + 1) % 3], cols[:, (other + 2) % 3])
    X_WB = pose(cols, [0.5, 0.1, TABLE_Z + ref.extents[down_axis] / 2])
    return OrientedBox.from_mesh(mesh, X_WB @ np.linalg.inv(ref.X_WB))


def lowest(points: np.ndarray, T: np.ndarray) -> float:
    return float(np.min(points @ T[2, :3] + T[2, 3]))


def check_bottle_roll(box: OrientedBox, screw: PivotScrew, cap_W: np.ndarray) -> None:
    """The bottle rolls on its rounded base rim: always on the table, never into it, cap up at
    the end, and the screw is the roll's net displacement, about an axis next to the box edge."""
    np.testing.assert_allclose(screw.m, np.cross(screw.point, screw.u))
    assert screw.rolling is not None and screw.theta > 0.0
    pts, z0 = box.points_W, lowest(box.points_W, np.eye(4))
    for s in np.linspace(0.0, 1.0, 21):
        assert lowest(pts, screw.path_displacement(s)) == pytest.approx(z0, abs=1e-9)
    np.testing.assert_allclose(screw.path_displacement(1.0), screw.displacement(1.0), atol=1e-12)
    np.testing.assert_allclose(screw.displacement()[:3, :3] @ cap_W, [0, 0, 1], atol=1e-9)
    assert moved(box, screw, 0.1).center[2] > box.center[2]
    edge = box.edges[screw.edge_index].mean(axis=0)
    assert 0.0 < screw.point[2] - TABLE_Z < 0.005  # just above the table, inside the rim
    assert np.linalg.norm(np.cross(screw.point - edge, screw.u)) < 0.005
    # The rim is rounded: turning about the box edge would lift the bottle off the table.
    about_edge = PivotScrew(
        screw.edge_index, screw.theta, 0.0, screw.u, np.cross(edge, screw.u), edge,
        screw.up_axis_W, screw.grasp_width, screw.residual_tilt,
    )  # fmt: skip
    assert max(lowest(pts, about_edge.displacement(s)) for s in (0.4, 0.5, 0.6)) > z0 + 0.002


@pytest.mark.parametrize(("down_axis", "sign"), [(0, 1.0), (1, -1.0), (1, 1.0)])
def test_bottle_only_bottom_end_edges(bottle_mesh, rng, down_axis, sign) -> None:
    box = bottle_lying(bottle_mesh, rng.uniform(-np.pi, np.pi), down_axis, sign)
    ground = ground_edges(box, TABLE_Z)
    assert len(ground) == 4
    ups = upright_axes("bottle", box.extents, box.R_WB)
    cands = candidate_edges(box, ups, TABLE_Z)
    cap = box.R_WB[:, 2]
    assert len(cands) == 1
    (c,) = cands
    assert (c.point - box.center) @ cap < 0.0  # bottom end
    check_bottle_roll(box, c, cap)
    assert c.grasp_width < box.extents[box.edge_axis[c.edge_index]]  # narrow cap
    assert c.grasp_width <= GRIPPER_MAX_OPENING - GRASP_MARGIN
    T = c.displacement()
    pts = box.points_W @ T[:3, :3].T + T[:3, 3]
    assert pts[:, 2].min() >= TABLE_Z - 1e-6
    top = pts[np.argmax(pts[:, 2])]
    assert np.linalg.norm(top[:2] - c.point[:2]) < box.extents.max()  # cap above the base
    cap_edges = [int(i) for i in ground if (box.edges[i].mean(0) - box.center) @ cap > 0.01]
    assert len(cap_edges) == 1
    with pytest.raises(ValueError, match=r"not admissible: would not stand the object up"):
        choose_pivot_edge(box, ups, TABLE_Z, edge=cap_edges[0])


def test_grasp_width_slab_is_narrower_at_cap(bottle_mesh) -> None:
    box = bottle_lying(bottle_mesh, 0.3, 1, 1.0)
    widths = {int(i): grasp_width(box, int(i)) for i in ground_edges(box, TABLE_Z)}
    across = [i for i in widths if box.edge_axis[i] == 0]
    bottom, cap_end = sorted(across, key=lambda i: box.edges[i].mean(0) @ box.R_WB[:, 2])
    assert widths[bottom] < 0.05 < box.extents[0] - 0.02  # grasp at the cap
    assert widths[cap_end] > 0.08  # grasp at the wide bottom
    primitive = OrientedBox(box.X_WB, box.extents)
    assert grasp_width(primitive, bottom) == pytest.approx(box.extents[0])


def test_rolling_a_box_is_the_pivot_about_its_edge(rng: np.random.Generator) -> None:
    box = lying_cuboid(rng)
    screw = pivot_screw(box, 4, upright_axes("cuboid", box.extents, box.R_WB), TABLE_Z)
    roll = rolling_contact(box.vertices, screw.u, screw.theta)
    assert len(roll.breaks) == 1  # one pivot, the edge, all the way to the end face
    for s in np.linspace(0.0, 1.0, 11):
        np.testing.assert_allclose(
            roll.displacement(s * screw.theta), screw.displacement(s), atol=1e-12
        )
    edge = box.edges[4]
    np.testing.assert_allclose(
        np.cross(roll.axis_point(box.center) - edge[0], screw.u), 0, atol=1e-12
    )


def test_a_disc_rolls_without_slipping() -> None:
    """A cylinder lying along y turned about +y rolls toward +x (u x z) by its radius per radian."""
    rho, n = 0.02, 2000
    a = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    ring = np.column_stack([rho * np.cos(a), np.zeros(n), TABLE_Z + rho + rho * np.sin(a)])
    pts = np.concatenate([ring + np.array([0.0, y, 0.0]) for y in (-0.05, 0.05)])
    u = np.array([0.0, 1.0, 0.0])
    roll = rolling_contact(pts, u, np.pi / 2)
    D = roll.displacement(np.pi / 2)
    centre = D[:3, :3] @ [0.0, 0.0, TABLE_Z + rho] + D[:3, 3]
    np.testing.assert_allclose(centre, [rho * np.pi / 2, 0.0, TABLE_Z + rho], atol=1e-6)
    for phi in np.linspace(0.0, np.pi / 2, 7):
        assert lowest(pts, roll.displacement(phi)) == pytest.approx(TABLE_Z, abs=1e-6)
    with pytest.raises(ValueError, match="horizontal axis"):
        rolling_contact(pts, [0.0, 0.6, 0.8], 1.0)


def test_cylinder_on_its_side(rng: np.random.Generator) -> None:
    r, h = 0.03, 0.15
    for _ in range(5):
        R = rot_z(rng.uniform(-np.pi, np.pi)) @ rotation_about([1.0, 0.0, 0.0], np.pi / 2)
        R = R @ rotation_about([0.0, 0.0, 1.0], rng.uniform(0.0, 2 * np.pi))  # any roll
        box = OrientedBox.from_cylinder(r, h, pose(R, [0.4, -0.2, TABLE_Z + r]))
        assert len(ground_edges(box, TABLE_Z)) == 4
        cands = candidate_edges(box, upright_axes("cylinder", box.extents, box.R_WB), TABLE_Z)
        assert len(cands) == 2 and {box.edge_axis[c.edge_index] for c in cands} == {0}
        for c in cands:
            assert c.theta == pytest.approx(np.pi / 2)
            assert c.grasp_width == pytest.approx(2 * r)
            check_pivot(box, c, c.up_axis_W)
            assert abs(moved(box, c).R_WB[2, 2]) == pytest.approx(1.0)


def test_default_is_farthest_from_base(rng: np.random.Generator) -> None:
    box = lying_cuboid(rng)
    ups = upright_axes("cuboid", box.extents, box.R_WB)
    for base_xy in ([0.0, 0.0], [1.0, 0.5], [0.45, -0.9]):
        dist = {
            c.edge_index: np.linalg.norm(c.point[:2] - base_xy)
            for c in candidate_edges(box, ups, TABLE_Z)
        }
        chosen = choose_pivot_edge(box, ups, TABLE_Z, base_xy=base_xy)
        assert chosen.edge_index == max(dist, key=dist.__getitem__)
        assert chosen.base_distance == pytest.approx(max(dist.values()))
    user = choose_pivot_edge(box, ups, TABLE_Z, edge=5)
    assert user.edge_index == 5


def test_errors_name_the_valid_choices(rng: np.random.Generator) -> None:
    box = lying_cuboid(rng)
    ups = upright_axes("cuboid", box.extents, box.R_WB)
    with pytest.raises(
        ValueError, match=r"edge index 12 out of range: valid OBB edges are 0\.\.11"
    ):
        choose_pivot_edge(box, ups, TABLE_Z, edge=12)
    with pytest.raises(
        ValueError,
        match=r"edge 0 is not admissible: .*parallel to the edge.*"
        r"admissible edges: \[4, 5\]",
    ):
        choose_pivot_edge(box, ups, TABLE_Z, edge=0)
    with pytest.raises(ValueError, match=r"edge 11 is not admissible: not on the table"):
        choose_pivot_edge(box, ups, TABLE_Z, edge=11)
    wide = lying_cuboid(rng, np.array([0.2, 0.1, 0.04]))
    assert candidate_edges(wide, ups, TABLE_Z) == []
    with pytest.raises(
        ValueError,
        match=r"no admissible pivot edge: .*edge 4: grasp too wide "
        r"\(0\.100 m > 0\.070 m",
    ):
        choose_pivot_edge(wide, upright_axes("cuboid", wide.extents, wide.R_WB), TABLE_Z)
    upright = OrientedBox.from_box(SIZE[[1, 2, 0]], pose(rot_z(0.4), [0.5, 0.0, TABLE_Z + 0.1]))
    with pytest.raises(ValueError, match="object is already upright"):
        choose_pivot_edge(upright, upright_axes("cuboid", upright.extents, upright.R_WB), TABLE_Z)
    with pytest.raises(
        ValueError,
        match=r"edge 4 would not stand the object up: up axis .* is "
        "parallel to the edge",
    ):
        pivot_screw(box, 4, box.R_WB[:, 1], TABLE_Z)
    with pytest.raises(ValueError, match="Unknown object kind 'sphere'"):
        upright_axes("sphere", box.extents, box.R_WB)
    floating = OrientedBox(pose(np.eye(3), [0.5, 0.0, TABLE_Z + 0.3]), SIZE)
    with pytest.raises(ValueError, match="no OBB edge lies on the table"):
        choose_pivot_edge(floating, [[1.0, 0.0, 0.0]], TABLE_Z)


def test_a_precomputed_report_gives_the_same_screws(rng: np.random.Generator) -> None:
    from reorient.geometry.edges import check_tilted, edge_report

    box = lying_cuboid(rng)
    ups = upright_axes("cuboid", box.extents, box.R_WB)
    report = edge_report(box, ups, TABLE_Z)
    for a, b in zip(
        candidate_edges(box, ups, TABLE_Z),
        candidate_edges(box, ups, TABLE_Z, report=report),
        strict=True,
    ):
        assert a.edge_index == b.edge_index and np.array_equal(a.m, b.m) and a.theta == b.theta
    chosen = choose_pivot_edge(box, ups, TABLE_Z, report=report)
    assert chosen.edge_index == choose_pivot_edge(box, ups, TABLE_Z).edge_index
    assert check_tilted(ups).shape == (2, 3)
    upright = OrientedBox.from_box(SIZE[[1, 2, 0]], pose(rot_z(0.4), [0.5, 0.0, TABLE_Z + 0.1]))
    with pytest.raises(ValueError, match="object is already upright"):
        check_tilted(upright_axes("cuboid", upright.extents, upright.R_WB))
