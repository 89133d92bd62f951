"""Resting poses with facet merging, and the pivot graph between them."""

import itertools

import numpy as np
import pytest
import trimesh

from reorient.geometry.mesh_object import object_model, ycb_object, ycb_objects
from reorient.geometry.objects import ObjectSpec, bottle_mesh, upright_axes
from reorient.geometry.stable import pivot_graph, stable_poses


def _corners(half):
    return np.array(list(itertools.product(*[(-h, h) for h in half])))


def chamfered_box(extents, r):
    """A box with every edge bevelled at 45 deg by ``r``: the hull of three shrunk boxes."""
    half = 0.5 * np.asarray(extents)
    pts = np.vstack([_corners(half - r * np.eye(3)[k]) for k in range(3)])
    return trimesh.convex.convex_hull(pts)


def rounded_box(extents, r):
    """A box with edges and corners rounded by ``r``, as a scan's hull: hundreds of facets."""
    dirs = trimesh.creation.icosphere(subdivisions=2).vertices
    pts = (_corners(0.5 * np.asarray(extents) - r)[:, None, :] + r * dirs[None]).reshape(-1, 3)
    return trimesh.convex.convex_hull(pts)


EXTENTS = (0.05, 0.07, 0.15)


@pytest.mark.parametrize("make", [chamfered_box, rounded_box])
def test_facet_merging_on_a_bevelled_box_gives_six_poses_and_twelve_pivots(make):
    mesh = make(EXTENTS, 0.006)
    assert len(mesh.faces) > 12
    graph = pivot_graph(mesh, upright_axes("cuboid", EXTENTS))
    normals = np.array([p.normal_O for p in graph.poses])
    assert len(graph.poses) == 6
    np.testing.assert_allclose(np.abs(normals).max(axis=1), 1.0, atol=1e-6)  # the six faces
    assert sum(p.probability for p in graph.poses) == pytest.approx(1.0)
    assert len(graph.undirected) == 12
    assert all(p.angle == pytest.approx(np.pi / 2) for p in graph.pivots)
    # The pivot edge is the line where the two face planes meet, just outside the bevel.
    for p in graph.pivots:
        a, b = graph.poses[p.source], graph.poses[p.target]
        assert a.normal_O @ p.point_O == pytest.approx(a.offset)
        assert b.normal_O @ p.point_O == pytest.approx(b.offset)
    # Upright: the long axis (body z) vertical, either way up.
    assert {tuple(np.round(graph.poses[i].normal_O)) for i in graph.upright} == {
        (0.0, 0.0, 1.0), (0.0, 0.0, -1.0)}  # fmt: skip
    assert graph.unreachable() == []


def test_on_a_cube_any_face_reaches_any_face_in_at_most_two_pivots():
    graph = pivot_graph(trimesh.creation.box([0.05] * 3), upright_axes("cuboid", [0.05] * 3))
    assert len(graph.poses) == 6
    for a, b in itertools.product(range(6), repeat=2):
        plan = graph.plan(a, [b])
        opposite = graph.poses[a].normal_O @ graph.poses[b].normal_O < -0.99
        assert plan is not None and len(plan) == (0 if a == b else 2 if opposite else 1)
        if plan:
            assert plan[0].source == a and plan[-1].target == b
            assert all(q.graspable for q in plan)


def test_a_flat_box_too_wide_to_grasp_is_unreachable():
    extents = (0.20, 0.15, 0.02)
    graph = pivot_graph(trimesh.creation.box(extents), upright_axes("cuboid", extents))
    flat = [p.index for p in graph.poses if abs(p.normal_O[2]) > 0.99]
    assert len(flat) == 2 and sorted(graph.unreachable()) == sorted(flat)
    assert all(graph.plan(i) is None for i in flat)
    assert graph.unreachable_mass() == pytest.approx(sum(graph.poses[i].probability for i in flat))
    assert graph.unreachable_mass() > 0.8  # it mostly lies flat
    # Its pivots from lying flat exist, but every grasp is wider than the gripper.
    assert all(not p.graspable and p.width > 0.07 for p in graph.pivots if p.source in flat)


def test_the_bottle_stands_up_from_every_side_in_one_pivot():
    mesh = bottle_mesh()
    poses = stable_poses(mesh)
    assert sum(p.probability for p in poses) == pytest.approx(1.0)
    graph = pivot_graph(mesh, upright_axes("bottle", mesh.extents))
    (base,) = graph.upright
    assert graph.poses[base].normal_O @ [0.0, 0.0, -1.0] > 0.99  # resting on its base
    sides = [p.index for p in graph.poses if abs(p.normal_O[2]) < 0.2]
    assert len(sides) >= 4 and sum(graph.poses[i].probability for i in sides) > 0.9
    for i in sides:
        plan = graph.plan(i)
        assert plan is not None and len(plan) == 1
        # Grasped at the cap, so the fingers close across its narrow end.
        assert plan[0].angle == pytest.approx(np.pi / 2, abs=0.05) and plan[0].width < 0.05
    assert graph.unreachable() == []


def test_the_upside_down_bottle_rolls_over_its_shoulder_then_stands_up():
    graph = ycb_object("bottle").graph
    (cap,) = [p.index for p in graph.poses if p.normal_O[2] > 0.99]  # standing on its cap
    plan = graph.plan(cap)
    assert plan is not None and len(plan) == 2
    first, second = plan
    # Cap and side meet in a line 34 mm outside the bottle's shoulder: it rolls over the hull
    # between them, grasped across its base (narrower than the gripper); then a plain pivot up.
    assert first.rolls and first.graspable and first.width < 0.07
    assert abs(graph.poses[first.target].normal_O[2]) < 0.1  # onto a side
    assert not second.rolls and second.target in graph.upright
    assert sum(p.angle for p in plan) == pytest.approx(np.pi, abs=0.02)


def test_a_roll_stops_on_a_resting_face_on_the_way():
    # A hexagonal prism on a side face: the faces 120 deg apart meet across the one between,
    # which it would come to rest on; so only neighbours (60 deg) and its end faces are joined.
    prism = trimesh.creation.cylinder(radius=0.03, height=0.06, sections=6)
    graph = pivot_graph(prism, upright_axes("cylinder", [0.06, 0.06, 0.06]))
    sides = [p.index for p in graph.poses if abs(p.normal_O[2]) < 0.1]
    assert len(sides) == 6
    for p in graph.pivots:
        a, b = graph.poses[p.source].normal_O, graph.poses[p.target].normal_O
        if p.source in sides and p.target in sides:
            assert a @ b == pytest.approx(0.5)  # neighbours only
        assert not p.rolls  # every pair it joins meets at an edge of the prism


def test_every_object_kind_has_resting_poses_and_a_pivot_graph():
    """One code path for all objects: primitives, the bottle and the vendored YCB scans."""
    objs = [object_model(ObjectSpec.cuboid(0.05, 0.06, 0.16)),
            object_model(ObjectSpec.cylinder(0.03, 0.15))]  # fmt: skip
    objs += [ycb_object(kind) for kind in ycb_objects()]
    assert len(objs) >= 3
    for obj in objs:
        assert obj.mesh.is_watertight and obj.mass > 0, obj.kind
        poses = obj.stable_poses
        assert poses and sum(p.probability for p in poses) == pytest.approx(1.0), obj.kind
        graph = obj.graph
        assert graph.upright, f"{obj.kind}: no upright resting pose"
        assert 0.0 <= graph.unreachable_mass() < 1.0, obj.kind
    with pytest.raises(ValueError, match="vendored"):
        ycb_object("teapot")


def test_the_batched_edge_lines_are_the_per_pair_arithmetic():
    """Every pose pair's edge line (axis and point, bit for bit) and its rise during the turn
    (to rounding) as one pair at a time computes them, on a cylinder's many lying poses and the
    bottle's rolls."""
    from reorient.geometry.stable import _SLERP_T, _edge_lines, _stable

    cylinder = trimesh.creation.cylinder(radius=0.03, height=0.12, sections=48)
    for mesh in (cylinder, ycb_object("bottle").mesh):
        com = np.asarray(mesh.center_mass)
        poses = _stable(mesh, com, 12.0)
        verts = np.asarray(mesh.convex_hull.vertices)
        pairs, axes, points, angles, lifts = _edge_lines(poses, verts, com)
        assert len(pairs) > 0
        for (a, b), axis, point, turn, lift in zip(pairs, axes, points, angles, lifts, strict=True):
            na, nb = poses[a].normal_O, poses[b].normal_O
            u = np.cross(na, nb)
            u /= np.linalg.norm(u)
            p = np.linalg.solve(np.stack([na, nb, u]), [poses[a].offset, poses[b].offset, u @ com])
            angle = np.arccos(np.clip(na @ nb, -1.0, 1.0))
            n = (np.sin((1 - _SLERP_T) * angle) * na + np.sin(_SLERP_T * angle) * nb) / np.sin(
                angle
            )
            rise = max(0.0, float((n @ p - (verts @ n.T).max(axis=0)).max()))
            assert np.allclose(axis, u, rtol=0, atol=1e-15) and np.array_equal(point, p)
            assert turn == angle
            assert abs(lift - rise) <= 1e-12


@pytest.mark.parametrize(
    "spec",
    [
        ObjectSpec.cylinder(0.015, 0.196),
        ObjectSpec.cylinder(0.035, 0.12),
        ObjectSpec.cuboid(0.05, 0.05, 0.1),
    ],
    ids=["thin_cylinder", "cylinder", "square_cuboid"],
)
def test_the_resting_poses_do_not_hang_on_the_last_bits(spec):
    """Symmetric faces have probabilities equal up to the last bits, which differ between CPUs:
    vertices moved by 1e-12 m (a few ulps) must give the same poses, in the same order."""
    mesh = object_model(spec).mesh
    reference = stable_poses(mesh)
    rng = np.random.default_rng(0)
    for _ in range(3):
        moved = trimesh.Trimesh(
            mesh.vertices + rng.normal(0, 1e-12, mesh.vertices.shape), mesh.faces
        )
        poses = stable_poses(moved)
        assert len(poses) == len(reference)
        for p, q in zip(poses, reference, strict=True):
            assert abs(p.probability - q.probability) < 1e-9
            np.testing.assert_allclose(p.normal_O, q.normal_O, atol=1e-9)


def test_a_graph_built_on_the_known_resting_poses_is_the_graph_built_alone():
    """An object model computes its resting poses once: its graph takes them, and is the graph
    :func:`pivot_graph` builds from the mesh alone, field for field."""
    model = object_model(ObjectSpec.cylinder(0.031, 0.13))
    alone = pivot_graph(model.mesh, model.up_axes_O)
    shared = model.graph
    assert all(a is b for a, b in zip(shared.poses, model.stable_poses, strict=True))
    assert shared.upright == alone.upright
    pairs = [
        *zip(alone.poses, shared.poses, strict=True),
        *zip(alone.pivots, shared.pivots, strict=True),
    ]
    for a, b in pairs:
        for name in a.__dataclass_fields__:
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
