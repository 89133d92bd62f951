"""Depth cameras and perception: back-projection against known geometry, the noise model, the
box fit, the geometric segmenter."""

import mujoco
import numpy as np
import pytest
import trimesh
from scipy.spatial import ConvexHull
from scipy.spatial.transform import Rotation

from reorient.geometry.mesh_object import object_model
from reorient.geometry.objects import (
    ALL_KINDS,
    MESH_KINDS,
    ObjectSpec,
    lowest_point_height,
    resting_pose_on_table,
)
from reorient.perception import (
    DepthNoise,
    backproject,
    cluster_points,
    gravity_aligned_box,
    intrinsics,
    remove_table,
    render_depth,
    render_labels,
    split_touching,
    table_tolerance,
)
from reorient.perception.estimate import (
    SEGMENTERS,
    estimate_errors,
    estimate_objects,
    match_estimates,
)
from reorient.perception.hull import carved_hull, seen_object, visible_hull
from reorient.perception.perceive import belief
from reorient.perception.register import register_mesh
from reorient.rollout.controller import settle
from reorient.sim.cameras import CAMERA_RESOLUTION, camera_pose
from reorient.sim.panda import LOOK_Q
from reorient.sim.sampling import sample_scene, scene_rng
from reorient.sim.scene import TABLE_Z, build_scene


def _box_cloud(extents, center, yaw, n=4000, rng=None):
    """Points on the top face and the four sides of a box standing on the table."""
    rng = rng or np.random.default_rng(0)
    a, b, h = np.asarray(extents) / 2
    faces = [(0, 2 * a, 2 * b)] + [(1, 2 * a, 2 * h)] * 2 + [(2, 2 * b, 2 * h)] * 2
    pts = []
    for k, (kind, s, t) in enumerate(faces):
        u, v = rng.uniform(-0.5, 0.5, (2, n)) * [[s], [t]]
        if kind == 0:
            p = np.stack([u, v, np.full(n, h)], 1)
        elif kind == 1:
            p = np.stack([u, np.full(n, b if k == 1 else -b), v], 1)
        else:
            p = np.stack([np.full(n, a if k == 3 else -a), u, v], 1)
        pts.append(p)
    p = np.vstack(pts) + np.array([0.0, 0.0, h])
    c, s_ = np.cos(yaw), np.sin(yaw)
    R = np.array([[c, -s_, 0], [s_, c, 0], [0, 0, 1]])
    return p @ R.T + [center[0], center[1], TABLE_Z]


@pytest.mark.parametrize("yaw", [0.0, 0.4, 1.3])
def test_box_fit_is_exact_without_noise(yaw):
    box = gravity_aligned_box(_box_cloud([0.2, 0.05, 0.05], [0.5, 0.1], yaw), TABLE_Z, trim=0.0)
    np.testing.assert_allclose(box.extents, [0.2, 0.05, 0.05], atol=2e-3)
    np.testing.assert_allclose(box.center, [0.5, 0.1, 0.025], atol=1e-3)
    assert abs(np.angle(np.exp(2j * (box.yaw - yaw)))) / 2 < np.radians(0.5)


def test_box_fit_stays_within_millimetres_at_one_millimetre_noise():
    rng = np.random.default_rng(3)
    pts = _box_cloud([0.2, 0.05, 0.05], [0.45, -0.2], 0.7, rng=rng)
    # Depth noise moves each point along its ray from a camera overhead.
    rays = pts - [0.1, 0.0, TABLE_Z + 1.4]
    rays /= np.linalg.norm(rays, axis=1, keepdims=True)
    pts += rng.normal(scale=0.001, size=(len(pts), 1)) * rays
    box = gravity_aligned_box(pts, TABLE_Z)
    assert np.abs(box.extents - [0.2, 0.05, 0.05]).max() < 0.005
    assert np.linalg.norm(box.center[:2] - [0.45, -0.2]) < 0.002
    assert abs(np.angle(np.exp(2j * (box.yaw - 0.7)))) / 2 < np.radians(1.0)
    with pytest.raises(ValueError, match="at least 3"):
        gravity_aligned_box(pts[:2], TABLE_Z)


def test_noise_model_statistics():
    K = np.array([[500.0, 0, 80], [0, 500.0, 60], [0, 0, 1]])
    rng = np.random.default_rng(0)
    noise = DepthNoise(sigma_1m=0.001, quantum=0.0, grazing_deg=90.0)
    for d in (1.0, 2.0):
        out = noise.apply(np.full((120, 160), d), K, rng)
        assert np.std(out - d) == pytest.approx(0.001 * d**2, rel=0.05)  # grows with d^2
        assert abs(np.mean(out - d)) < 1e-4
    q = DepthNoise(sigma_1m=0.0, quantum=0.001, grazing_deg=90.0).apply(
        np.full((4, 4), 0.70042), K, rng)  # fmt: skip
    np.testing.assert_allclose(q, 0.700)
    # A plane seen at 85 deg from its normal returns nothing; one seen head-on keeps every pixel.
    alpha = np.radians(85.0)  # the plane n.P = n.(0, 0, -1), n = (0, sin a, cos a)
    y = -(np.mgrid[0:120, 0:160][0] + 0.5 - 60) / 500.0
    tilted = np.cos(alpha) / (np.cos(alpha) - y * np.sin(alpha))
    tilted[tilted <= 0] = 0.0
    dropped = DepthNoise(quantum=0.0).apply(tilted, K, rng)
    x = (np.mgrid[0:120, 0:160][1] + 0.5 - 80) / 500.0
    ray = np.stack([x, y, -np.ones_like(x)], -1)
    n = np.array([0.0, np.sin(alpha), np.cos(alpha)])
    angle = np.degrees(np.arccos(np.abs(ray @ n) / np.linalg.norm(ray, axis=-1)))
    inner = (tilted > 0) & (np.pad(np.ones((110, 150)), 5) > 0)
    assert (dropped[inner & (angle > 81)] == 0).all() and (dropped[inner & (angle < 79)] > 0).all()
    assert (inner & (angle > 81)).sum() > 1000 and (inner & (angle < 79)).sum() > 100
    flat = DepthNoise(quantum=0.0).apply(np.full((120, 160), 1.0), K, rng)
    assert (flat > 0).all()
    with pytest.raises(ValueError, match="sigma_1m"):
        DepthNoise(sigma_1m=-1.0)


def test_geometric_segmenter_splits_objects_20_mm_apart():
    a = _box_cloud([0.10, 0.05, 0.05], [0.50, 0.0], 0.0)
    b = _box_cloud([0.10, 0.05, 0.05], [0.50, 0.07], 0.0)  # 20 mm gap between their sides
    clusters = cluster_points(np.vstack([a, b]))
    assert len(clusters) == 2 and sorted(map(len, clusters)) == [len(a), len(b)]


def _touching_box_and_cylinder(spacing=0.003):
    """A 60 mm high box (x from -60 to 0 mm) and a lying 25 mm cylinder against its side (axis
    along y at x = 25 mm), both 150 mm long, as seen from straight above: a grid of points at the
    top of the height map."""
    x, y = np.meshgrid(np.arange(-0.06, 0.05, spacing) + 1e-4, np.arange(-0.075, 0.075, spacing))
    top = np.where(x < 0.0, 0.06, 0.025 + np.sqrt(np.clip(0.025**2 - (x - 0.025) ** 2, 0, None)))
    return np.stack([x.ravel(), y.ravel(), TABLE_Z + top.ravel()], 1)


def test_touching_objects_are_split_at_the_saddle_between_their_peaks():
    # One cluster on the table plane; in 3-D the cylinder's side falls away from the box's top.
    pts = _touching_box_and_cylinder()
    (merged,) = cluster_points(pts)
    parts = split_touching([merged], 2, TABLE_Z)
    assert len(parts) == 2 and sum(map(len, parts)) == len(merged)
    box, cylinder = sorted(parts, key=lambda p: p[:, 0].mean())
    assert (box[:, 0] < 0.0).all() and (cylinder[:, 0] > 0.0).all()
    assert split_touching([merged], 1, TABLE_Z) == [merged]  # only when objects are missing


def test_the_table_band_follows_the_table_noise():
    rng = np.random.default_rng(0)
    xy = rng.uniform(-0.5, 0.5, (100_000, 2))
    for sigma in (0.0, 0.002, 0.006):
        table = np.column_stack([xy, TABLE_Z + sigma * rng.normal(size=len(xy))])
        tol = table_tolerance(table, TABLE_Z)
        assert tol == pytest.approx(max(0.004, 3.0 * sigma), rel=0.03)
        assert (table[:, 2] - TABLE_Z > tol).mean() < 0.002
        assert cluster_points(remove_table(table, TABLE_Z)) == []  # what is left is scattered


@pytest.fixture(scope="module")
def rendered():
    objs = [ObjectSpec.cuboid(0.06, 0.05, 0.18), ObjectSpec.cylinder(0.03, 0.14)]
    lying = np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]])  # body z along world y
    X = [resting_pose_on_table(objs[0], np.eye(3), [0.45, 0.25], TABLE_Z),
         resting_pose_on_table(objs[1], lying, [0.40, -0.30], TABLE_Z)]  # fmt: skip
    scene = build_scene(objs, X)
    data = scene.make_data()
    w, h = CAMERA_RESOLUTION["overhead"]
    with mujoco.Renderer(scene.model, height=h, width=w) as renderer:
        depth = render_depth(renderer, data, "overhead")
        labels = render_labels(renderer, data, "overhead", scene.body_ids)
    K = intrinsics(scene.model, "overhead", w, h)
    return scene, data, depth, K, labels


def test_backprojection_puts_the_table_on_its_plane_and_the_box_on_its_pose(rendered):
    scene, data, depth, K, _ = rendered
    pts = backproject(depth, K, camera_pose(scene.model, data, "overhead"))
    far = pts[(np.hypot(pts[:, 0], pts[:, 1]) > 0.45)
              & (np.hypot(pts[:, 0] - 0.45, pts[:, 1] - 0.25) > 0.15)
              & (np.hypot(pts[:, 0] - 0.40, pts[:, 1] + 0.30) > 0.15)]  # fmt: skip
    table = far[np.abs(far[:, 2] - TABLE_Z) < 0.01]
    assert len(table) > 0.5 * len(far)
    assert np.abs(table[:, 2] - TABLE_Z).max() < 1e-4  # exact up to the depth buffer
    clouds = cluster_points(remove_table(pts, TABLE_Z))
    assert len(clouds) == 2
    cloud = min(clouds, key=lambda c: np.linalg.norm(c[:, :2].mean(0) - [0.45, 0.25]))
    box = gravity_aligned_box(cloud, TABLE_Z)
    pixel = 2 * 1.40 * np.tan(np.radians(29.0)) / 480  # 3.3 mm at the table
    np.testing.assert_allclose(box.center[:2], [0.45, 0.25], atol=pixel)
    np.testing.assert_allclose(box.extents, [0.06, 0.05, 0.18], atol=2 * pixel)  # standing
    assert abs(np.angle(np.exp(2j * box.yaw))) / 2 < np.radians(3.0)  # its 60 mm side along x


def test_a_tall_box_seen_obliquely_is_not_split(rendered):
    # Its side, seen 17 deg off vertical, is sampled in rows 11 mm apart: apart in 3-D, but each
    # row has the next one above it, so none is a peak of its own.
    scene, data, depth, K, _ = rendered
    points = backproject(depth, K, camera_pose(scene.model, data, "overhead"))
    clouds = cluster_points(remove_table(points, TABLE_Z))
    assert len(clouds) == 2
    assert len(split_touching(clouds, 3, TABLE_Z)) == 2


def test_the_grazing_dropout_keeps_the_edges_away_from_the_camera(rendered):
    # Without depth noise the dropout alone acts: the box of what is left is the box of the
    # noiseless points, far edge included (central differences across the silhouette's depth jump
    # dropped a pixel or two there: boxes 3-7 mm short on the side away from the camera).
    scene, data, depth, K, _ = rendered
    X_WC = camera_pose(scene.model, data, "overhead")
    kept = DepthNoise(sigma_1m=0.0, quantum=0.0).apply(depth, K, np.random.default_rng(0))
    assert (kept == 0).sum() > 0  # some pixels are seen too obliquely
    for image in (depth, kept):
        clouds = cluster_points(remove_table(backproject(image, K, X_WC), TABLE_Z))
        cloud = min(clouds, key=lambda c: np.linalg.norm(c[:, :2].mean(0) - [0.45, 0.25]))
        box = gravity_aligned_box(cloud, TABLE_Z, trim=0.0)
        if image is depth:
            reference = box
    np.testing.assert_allclose(box.extents, reference.extents, atol=1e-3)
    np.testing.assert_allclose(box.center, reference.center, atol=1e-3)


def test_the_grazing_angles_are_those_of_the_points_normals_bit_for_bit(rendered):
    """The plane-wise dropout angles equal the same arithmetic on (height, width, 3) points:
    one-sided differences by ``np.diff`` and ``np.pad``, ``np.cross``, ``np.linalg.norm``."""
    from reorient.perception.depth import _grazing, camera_points

    def reference(depth, K):
        P = camera_points(depth, K)
        sides = []
        for axis in (1, 0):
            d = np.diff(P, axis=axis)
            back = np.pad(d, [(1, 0) if a == axis else (0, 0) for a in range(3)], mode="edge")
            fwd = np.pad(d, [(0, 1) if a == axis else (0, 0) for a in range(3)], mode="edge")
            shorter = np.linalg.norm(back, axis=-1) < np.linalg.norm(fwd, axis=-1)
            sides.append(np.where(shorter[..., None], back, fwd))
        n = np.cross(*sides)
        norm = np.linalg.norm(n, axis=-1)
        ray = P / np.maximum(np.linalg.norm(P, axis=-1, keepdims=True), 1e-12)
        angle = np.arccos(np.clip(np.abs((n * ray).sum(-1)) / np.maximum(norm, 1e-12), 0, 1))
        angle[(norm == 0.0) | (depth <= 0.0)] = 0.5 * np.pi
        return angle

    _, _, depth, K, _ = rendered
    noisy = DepthNoise(sigma_1m=0.003).apply(depth, K, np.random.default_rng(1))
    for image in (depth, noisy, depth[:7, :5]):
        assert np.array_equal(_grazing(image, K), reference(image, K))


def test_both_segmenters_find_the_same_objects(rendered):
    """The geometric segmenter (no labels) and the renderer's labels give the same clouds."""
    scene, data, depth, K, labels = rendered
    X_WC = camera_pose(scene.model, data, "overhead")
    assert set(np.unique(labels)) == {-1, 0, 1}
    geometric = cluster_points(remove_table(backproject(depth, K, X_WC), TABLE_Z))
    for i in range(2):
        mine = np.where(labels == i, depth, 0.0)
        truth = remove_table(backproject(mine, K, X_WC), TABLE_Z)
        match = min(geometric, key=lambda c: np.linalg.norm(c.mean(0) - truth.mean(0)))
        assert abs(len(match) - len(truth)) <= 0.02 * len(truth)
        a = gravity_aligned_box(match, TABLE_Z)
        b = gravity_aligned_box(truth, TABLE_Z)
        np.testing.assert_allclose(a.center, b.center, atol=1e-3)
    # The cylinder lies along world y: its box is 140 mm long, 60 mm wide and high. Seen 20 deg
    # off vertical, the visible surface spans only 2 r cos(20 deg) across: 56 mm, then pixels.
    cyl = gravity_aligned_box(remove_table(backproject(np.where(labels == 1, depth, 0.0), K,
                                                       X_WC), TABLE_Z), TABLE_Z)  # fmt: skip
    np.testing.assert_allclose(cyl.extents, [0.14, 0.056, 0.06], atol=0.005)
    assert abs(np.cos(cyl.yaw)) < 0.05  # the long side along y


@pytest.mark.parametrize("kind", MESH_KINDS)
def test_a_scan_is_registered_on_each_of_its_resting_poses(kind):
    """Every resting pose of every scan, at a drawn turn and place, rendered by the overhead
    camera at 1 mm noise: the registration finds where its up axis points (what the pivots are
    planned for; up to the half turns that look alike to a depth camera, ``look_alike_turns_O``:
    the soup can's two ends) and its place."""
    spec = ObjectSpec.scan(kind)
    model = object_model(spec)
    rng = np.random.default_rng(3)
    scene = build_scene([spec], [model.graph.poses[0].X_WO([0.5, 0.0], TABLE_Z)])
    data = scene.make_data()
    data.qpos[scene.arm_qpos_adr] = LOOK_Q  # the arm out of the camera's view
    w, h = CAMERA_RESOLUTION["overhead"]
    K = intrinsics(scene.model, "overhead", w, h)
    eye = camera_pose(scene.model, data, "overhead")[:3, 3]
    noise = DepthNoise(sigma_1m=0.001)
    with mujoco.Renderer(scene.model, height=h, width=w) as renderer:
        for pose in model.graph.poses:
            X = pose.X_WO([rng.uniform(0.4, 0.65), rng.uniform(-0.3, 0.3)], TABLE_Z)
            X[:3, :3] = Rotation.from_euler("z", rng.uniform(0, 2 * np.pi)).as_matrix() @ X[:3, :3]
            scene.set_object_pose(data, 0, X)
            mujoco.mj_forward(scene.model, data)
            depth = noise.apply(render_depth(renderer, data, "overhead"), K, rng)
            pts = backproject(depth, K, camera_pose(scene.model, data, "overhead"))
            (cloud,) = cluster_points(remove_table(pts, TABLE_Z))
            box = gravity_aligned_box(cloud, TABLE_Z)
            reg = register_mesh(cloud, spec, box, TABLE_Z, eye, rng)
            up = X[:3, :3] @ model.up_axes_O[0]
            up_err = min(
                np.degrees(
                    np.arccos(np.clip(up @ (reg.X_WO[:3, :3] @ S @ model.up_axes_O[0]), -1, 1))
                )
                for S in (np.eye(3), *model.look_alike_turns_O)
            )
            assert up_err < 5.0, (pose.index, up_err)
            assert np.linalg.norm(reg.X_WO[:2, 3] - X[:2, 3]) < 0.004, pose.index
            assert abs(lowest_point_height(spec, reg.X_WO, TABLE_Z)) < 1e-9  # on the table


def test_estimates_of_a_random_scene_match_its_objects():
    """Every object of a drawn scene is found by both segmenters, within a few millimetres."""
    # Scene 3 of seed 4: in scene 2 neither segmenter finds the cylinder (a `perception`
    # failure in a rollout: the few objects per study the overhead view misses).
    placed = sample_scene(["cuboid", "cylinder", "bottle"], scene_rng(4, 3))
    scene = build_scene([q.spec for q in placed], [q.X_WO for q in placed])
    data = scene.make_data()
    settle(scene, data)
    w, h = CAMERA_RESOLUTION["overhead"]
    with mujoco.Renderer(scene.model, height=h, width=w) as renderer:
        for segmenter in SEGMENTERS:
            rng = np.random.default_rng(0)
            est = estimate_objects(scene, data, renderer, DepthNoise(0.001), rng,
                                   segmenter=segmenter)  # fmt: skip
            matched = match_estimates(scene, data, est)
            assert all(m is not None for m in matched), segmenter
            eye = camera_pose(scene.model, data, "overhead")[:3, 3]
            for k, m in enumerate(matched):
                obj, X = scene.objects[k], scene.object_pose(data, k)
                b = belief(obj.kind, m, TABLE_Z, rng, eye)
                err = estimate_errors(obj, X, m, TABLE_Z, X_WO_estimated=b.X_WO)
                assert err["est_center_error_m"] < 0.01, (segmenter, k, err)
                assert err["est_up_error_deg"] < 10.0, (segmenter, k, err)


def test_an_unknown_object_s_visible_hull_holds_it_and_gives_a_pivot_graph():
    """The bottle lying on its side, seen by the overhead camera as an object with no model: the
    hull of its points and their shadow holds it, its tallest resting pose stands it up, and
    the hull's pivot graph has a plan from where it lies."""
    spec = ObjectSpec.scan("bottle")
    truth = object_model(spec)
    X = truth.graph.poses[0].X_WO([0.52, 0.08], TABLE_Z)
    X[:3, :3] = Rotation.from_euler("z", 0.7).as_matrix() @ X[:3, :3]
    scene = build_scene([spec], [X])
    data = scene.make_data()
    data.qpos[scene.arm_qpos_adr] = LOOK_Q
    mujoco.mj_forward(scene.model, data)
    w, h = CAMERA_RESOLUTION["overhead"]
    K = intrinsics(scene.model, "overhead", w, h)
    X_WC = camera_pose(scene.model, data, "overhead")
    with mujoco.Renderer(scene.model, height=h, width=w) as renderer:
        depth = DepthNoise(sigma_1m=0.001).apply(
            render_depth(renderer, data, "overhead"), K, np.random.default_rng(1)
        )
    (cloud,) = cluster_points(remove_table(backproject(depth, K, X_WC), TABLE_Z))
    hull = visible_hull(cloud, X_WC[:3, 3], TABLE_Z)
    V = np.asarray(truth.mesh.vertices) @ X[:3, :3].T + X[:3, 3]
    eq = ConvexHull(hull.vertices).equations
    assert (V @ eq[:, :3].T + eq[:, 3]).max() < 0.005  # inside, but for noise and half a pixel
    assert hull.volume < 2.0 * truth.mesh.volume  # the shadow, not the table
    box = gravity_aligned_box(cloud, TABLE_Z)
    spec_seen, X_WO = seen_object(box, carved_hull([(cloud, X_WC[:3, 3])], TABLE_Z, box))
    assert spec_seen.is_seen_hull and spec_seen.kind not in ALL_KINDS
    assert seen_object(box, carved_hull([(cloud, X_WC[:3, 3])], TABLE_Z, box))[0] == spec_seen
    model = object_model(spec_seen)
    up = X[:3, :3] @ truth.up_axes_O[0]
    # The goal stands it on its base, not its cap (both the same height: the likelier face),
    # its up axis the box's horizontal axis along the bottle.
    up_seen = X_WO[:3, :3] @ model.up_axes_O[0]
    assert np.degrees(np.arccos(up @ up_seen)) < 10.0 and abs(up_seen[2]) < 1e-9
    plan = model.graph.plan(model.resting_pose(X_WO[:3, :3]).index)
    assert plan is not None and len(plan) >= 1
    with pytest.raises(ValueError, match="at least 4 points"):
        visible_hull(cloud[:3], X_WC[:3, 3], TABLE_Z)


def test_a_second_view_from_above_carves_the_visible_hull_and_still_holds_the_object():
    """A lying box seen by the overhead camera and by a camera straight above it: each view's
    hull holds it, and so does their intersection, which is smaller than either."""
    box = trimesh.creation.box((0.06, 0.05, 0.15))
    R = Rotation.from_euler("y", 90, degrees=True).as_matrix()  # lying, its long axis along x
    X = np.eye(4)
    X[:3, :3], X[:3, 3] = R, [0.5, 0.2, TABLE_Z + 0.03]
    box.apply_transform(X)
    # The box's surface points that each eye sees (facing it), as a depth camera returns them.
    pts, faces = trimesh.sample.sample_surface_even(box, 60000, seed=0)
    normals = box.face_normals[faces]
    overhead, above = np.array([0.0, 0.0, TABLE_Z + 1.4]), np.array([0.5, 0.2, TABLE_Z + 0.41])

    def seen(eye):
        ray = eye - pts
        cos = (normals * ray).sum(1) / np.linalg.norm(ray, axis=1)
        return pts[(cos > np.cos(np.radians(80))) & (pts[:, 2] > TABLE_Z + 0.003)]

    views = [(seen(overhead), overhead), (seen(above), above)]
    one = visible_hull(*views[0], TABLE_Z)
    both = carved_hull(views, TABLE_Z)
    for hull in (one, both):
        eq = ConvexHull(hull.vertices).equations
        assert (box.vertices @ eq[:, :3].T + eq[:, 3]).max() < 0.002  # holds the box
    assert box.volume < both.volume < one.volume
    assert carved_hull(views[:1], TABLE_Z).volume == pytest.approx(one.volume)
    with pytest.raises(ValueError, match="do not meet"):
        far = pts[:, :] + [0.5, 0.0, 0.0]
        carved_hull([views[0], (far[far[:, 2] > TABLE_Z + 0.055], above)], TABLE_Z)
