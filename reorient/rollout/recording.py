"""Log rollouts to a Rerun ``.rrd`` file without a viewer.

Each :class:`RolloutRecorder` owns its own ``rr.RecordingStream`` (never the global one), so several
can write at once, e.g. in notebooks and tests. Entity layout:

- ``world/bodies/<body>``: one ``Transform3D`` per body on the timeline ``sim_time`` (world pose,
  from ``data.xpos``/``data.xquat``); ``world/bodies/<body>/<geom>``: its visual geoms, static, each
  with its fixed pose in the body frame;
- ``world/<name>``: boxes, edges, screw axes, paths and frames drawn by the planner;
- ``metrics/<name>``: scalar time series (``metrics/object_<i>_<kind>/...`` per object: the
  planned and actual height of its centre during its pivot and the position errors;
  ``metrics/gripper/opening_m``); ``log``: text messages;
- with depth perception, at every look: ``perception/<camera>/depth`` (the noisy depth image the
  robot saw, robot pixels removed), ``world/perception/object_<i>_<kind>/points`` (the object's
  segmented points), ``.../estimated_box`` (the box of its belief, magenta) beside
  ``.../true_box`` (the true one, grey).

Every recording carries a blueprint (:meth:`RolloutRecorder.blueprint`), the viewer's layout: a
large 3-D view of the table seen from behind the robot, and one time-series panel per object,
named after it.

MuJoCo quaternions are ``(w, x, y, z)``, Rerun's ``(x, y, z, w)``; :func:`_xyzw_from_wxyz` is the
only place that converts between them (see ``docs/conventions.md``).
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path
from types import TracebackType
from typing import Any

import mujoco
import numpy as np
import numpy.typing as npt
import rerun as rr
import rerun.blueprint as rrb

from reorient.geometry.edges import candidate_edges, ground_edges
from reorient.geometry.objects import object_box
from reorient.perception.perceive import Belief, Look
from reorient.planning.pivot import PivotPlan
from reorient.rollout.controller import Trace
from reorient.sim.scene import Scene

#: The 3-D view's camera: where it stands and what it looks at, in world [m].
CAMERA_POSITION = (-0.9, -1.1, 1.0)
CAMERA_TARGET = (0.35, 0.0, 0.05)
#: An 8-bit RGB colour.
Rgb = tuple[int, int, int]
#: Geom group of the Panda's collision-only geoms (never drawn).
COLLISION_GROUP = 3
# Plain ints: ``np.int32(6) in (mjtGeom.mjGEOM_BOX,)`` is False with MuJoCo 4 enums.
_MESH, _BOX, _PLANE, _CYL, _CAPSULE, _SPHERE, _ELLIPSOID = (
    int(getattr(mujoco.mjtGeom, f"mjGEOM_{n}"))
    for n in ("MESH", "BOX", "PLANE", "CYLINDER", "CAPSULE", "SPHERE", "ELLIPSOID")
)


def _xyzw_from_wxyz(q: npt.ArrayLike) -> np.ndarray:
    """Reorder quaternions (..., 4) from MuJoCo ``(w, x, y, z)`` to Rerun ``(x, y, z, w)``."""
    return np.roll(np.asarray(q, dtype=float), -1, axis=-1)


def _rgba8(rgba: npt.ArrayLike) -> list[int]:
    return [round(255 * float(np.clip(c, 0.0, 1.0))) for c in np.asarray(rgba).ravel()[:4]]


def _vertex_normals(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    fn = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])  # area weighted
    n = np.zeros_like(v)
    for k in range(3):
        np.add.at(n, f[:, k], fn)
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)


def _geom_archetype(m: mujoco.MjModel, g: int, color: list[int]) -> Any | None:
    """The Rerun archetype drawing geom ``g`` in its own frame, or ``None`` if unsupported."""
    t, size = int(m.geom_type[g]), m.geom_size[g]
    if t == _MESH:
        k = m.geom_dataid[g]
        va, vn = m.mesh_vertadr[k], m.mesh_vertnum[k]
        fa, fnum = m.mesh_faceadr[k], m.mesh_facenum[k]
        v = np.asarray(m.mesh_vert[va : va + vn], dtype=np.float32)
        f = np.asarray(m.mesh_face[fa : fa + fnum], dtype=np.uint32)
        return rr.Mesh3D(
            vertex_positions=v,
            triangle_indices=f,
            vertex_normals=_vertex_normals(v, f.astype(np.int64)).astype(np.float32),
            albedo_factor=color,
        )
    if t in (_BOX, _PLANE):
        half = size.copy() if t == _BOX else np.array([size[0], size[1], 0.0])
        return rr.Boxes3D(half_sizes=[half], colors=[color], fill_mode="solid")
    if t == _CYL:
        return rr.Cylinders3D(
            lengths=[2 * size[1]], radii=[size[0]], colors=[color], fill_mode="solid"
        )
    if t == _CAPSULE:
        return rr.Capsules3D(
            lengths=[2 * size[1]], radii=[size[0]], translations=[[0, 0, -size[1]]], colors=[color]
        )
    if t in (_SPHERE, _ELLIPSOID):
        half = [size[0]] * 3 if t == _SPHERE else size
        return rr.Ellipsoids3D(half_sizes=[half], colors=[color], fill_mode="solid")
    return None


class RolloutRecorder:
    """Write a scene and its rollout to a Rerun ``.rrd`` file.

    Args:
        scene: The scene whose model is drawn.
        path: Output ``.rrd`` file; its parent folder is created.
        application_id: Rerun application id.
        recording_name: Optional human-readable recording name.
        every: ``log_state`` logs body poses on every ``every``-th call only (physics runs at
            500 Hz; ``every=10`` gives 50 Hz, which is plenty for viewing).
        perception: Whether the rollout looks with depth perception (its layout then has a
            panel for the overhead depth image).
    """

    def __init__(
        self,
        scene: Scene,
        path: str | Path,
        application_id: str = "reorient",
        recording_name: str | None = None,
        *,
        every: int = 1,
        perception: bool = False,
    ) -> None:
        if every < 1:
            raise ValueError(f"every must be >= 1, got {every}")
        self.scene = scene
        self.path = Path(path)
        self.every = every
        self.perception = perception
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.rec = rr.RecordingStream(application_id, make_default=False)
        self.rec.save(self.path)
        if recording_name is not None:
            self.rec.send_recording_name(recording_name)
        m = scene.model
        self.body_paths = [
            f"world/bodies/{rr.escape_entity_path_part(m.body(b).name or f'body_{b}')}"
            for b in range(m.nbody)
        ]
        self._calls = 0
        self._static_done = False
        self._closed = False
        self.rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        self.rec.send_blueprint(self.blueprint())

    def object_name(self, i: int) -> str:
        """The entity name of object ``i``: ``object_<i>_<kind>``, e.g. ``object_2_bottle``."""
        return f"object_{i}_{self.scene.objects[i].kind}"

    def blueprint(self) -> rrb.Blueprint:
        """The viewer's layout: the 3-D scene large on the left, seen from behind the robot, and
        a column of time-series panels, one per object (planned and actual height of its centre,
        position errors) and one for the gripper."""
        series: list[Any] = [
            rrb.TimeSeriesView(origin=f"metrics/{name}", name=name)
            for name in (self.object_name(i) for i in range(len(self.scene.objects)))
        ]
        series.append(rrb.TimeSeriesView(origin="metrics/gripper", name="gripper"))
        if self.perception:
            series.insert(0, rrb.Spatial2DView(origin="perception/overhead", name="overhead depth"))
        eye = rrb.EyeControls3D(position=CAMERA_POSITION, look_target=CAMERA_TARGET,
                                eye_up=(0.0, 0.0, 1.0))  # fmt: skip
        return rrb.Blueprint(
            rrb.Horizontal(
                rrb.Spatial3DView(origin="world", name="scene", eye_controls=eye),
                rrb.Vertical(*series),
                column_shares=[3, 1],
            ),
            collapse_panels=True,
        )

    def log_static_scene(self) -> None:
        """Log every visual geom once, static, under its body (a second call does nothing).

        Skips collision-only geoms (group 3) and fully transparent geoms. Colours come from the
        geom's material if it has one, else from ``geom_rgba``.
        """
        if self._static_done:
            return
        m = self.scene.model
        for g in range(m.ngeom):
            rgba = m.mat_rgba[m.geom_matid[g]] if m.geom_matid[g] >= 0 else m.geom_rgba[g]
            if m.geom_group[g] == COLLISION_GROUP or rgba[3] <= 0.0:
                continue
            name = rr.escape_entity_path_part(m.geom(g).name or f"geom_{g}")
            shape = _geom_archetype(m, g, _rgba8(rgba))
            if shape is None:
                self.log_text(f"geom {name}: type {m.geom_type[g]} not drawn", level="WARN")
                continue
            quat = rr.Quaternion(xyzw=_xyzw_from_wxyz(m.geom_quat[g]))
            pose = rr.Transform3D(translation=m.geom_pos[g], quaternion=quat)
            path = f"{self.body_paths[m.geom_bodyid[g]]}/{name}"
            self.rec.log(path, pose, shape, static=True)
        self._static_done = True

    def set_time(self, t: float) -> None:
        """Set the current time on the ``sim_time`` timeline [s]."""
        self.rec.set_time("sim_time", duration=float(t))

    def log_state(self, data: mujoco.MjData, force: bool = False) -> bool:
        """Set the time to ``data.time`` and, on every ``every``-th call, log all body poses.

        Args:
            data: Simulation state (``mj_forward`` or ``mj_step`` must have filled ``xpos``).
            force: Log the poses even if this call is not an ``every``-th one.

        Returns:
            Whether poses were logged (log scalars at the same calls for a matching rate).
        """
        self.set_time(data.time)
        self._calls += 1
        if not force and (self._calls - 1) % self.every:
            return False
        quats = _xyzw_from_wxyz(data.xquat)
        for b in range(1, self.scene.model.nbody):
            tf = rr.Transform3D(translation=data.xpos[b], quaternion=quats[b])
            self.rec.log(self.body_paths[b], tf)
        return True

    def log_edges(
        self,
        name: str,
        edges: npt.ArrayLike,
        color: Rgb = (255, 255, 255),
        radius: float = 0.002,
        static: bool = False,
    ) -> None:
        """Draw line segments ``edges`` (k, 2, 3) in world at ``world/<name>``."""
        strips = np.asarray(edges, dtype=float).reshape(-1, 2, 3)
        self.rec.log(
            f"world/{name}", rr.LineStrips3D(strips, colors=[color], radii=[radius]), static=static
        )

    def log_obb(
        self,
        name: str,
        box: Any,
        color: Rgb = (0, 200, 255),
        radius: float = 0.0015,
        static: bool = False,
    ) -> None:
        """Draw a box from its ``.edges`` (12, 2, 3) and ``.vertices`` (8, 3) in world."""
        self.log_edges(f"{name}/edges", box.edges, color, radius, static)
        pts = rr.Points3D(np.asarray(box.vertices), colors=[color], radii=[2 * radius])
        self.rec.log(f"world/{name}/vertices", pts, static=static)

    def log_screw_axis(
        self,
        name: str,
        point: npt.ArrayLike,
        u: npt.ArrayLike,
        length: float = 0.2,
        color: Rgb = (255, 0, 255),
        static: bool = False,
    ) -> None:
        """Draw a screw axis: an arrow of ``length`` along unit ``u`` from ``point``, and the line
        through ``point`` along ``u`` spanning ``length`` on each side."""
        p, d = np.asarray(point, dtype=float), np.asarray(u, dtype=float)
        d = d / np.linalg.norm(d)
        arrow = rr.Arrows3D(origins=[p], vectors=[length * d], colors=[color], radii=[0.003])
        self.rec.log(f"world/{name}/arrow", arrow, static=static)
        self.log_edges(f"{name}/line", [[p - length * d, p + length * d]], color, 0.001, static)

    def log_path(
        self,
        name: str,
        points: npt.ArrayLike,
        color: Rgb = (255, 200, 0),
        radius: float = 0.001,
        static: bool = True,
    ) -> None:
        """Draw a polyline through ``points`` (n, 3), static or at the current time."""
        strip = rr.LineStrips3D([np.asarray(points, dtype=float)], colors=[color], radii=[radius])
        self.rec.log(f"world/{name}", strip, static=static)

    def log_frames(
        self, name: str, poses: npt.ArrayLike, scale: float = 0.03, static: bool = False
    ) -> None:
        """Draw small red/green/blue x/y/z axes for each pose in ``poses`` (n, 4, 4)."""
        X = np.asarray(poses, dtype=float).reshape(-1, 4, 4)
        origins = np.repeat(X[:, :3, 3], 3, axis=0)
        vectors = scale * np.swapaxes(X[:, :3, :3], 1, 2).reshape(-1, 3)  # columns = axes
        colors = np.tile(np.array([[255, 0, 0], [0, 255, 0], [0, 0, 255]], np.uint8), (len(X), 1))
        arrows = rr.Arrows3D(origins=origins, vectors=vectors, colors=colors, radii=0.1 * scale)
        self.rec.log(f"world/{name}", arrows, static=static)

    def log_scalars(self, mapping: dict[str, float]) -> None:
        """Log each value as a time series ``metrics/<name>`` at the current time."""
        for key, value in mapping.items():
            self.rec.log(f"metrics/{key}", rr.Scalars([float(value)]))

    def log_text(self, msg: str, level: str = "INFO") -> None:
        """Log a text message at the current time under ``log``."""
        self.rec.log("log", rr.TextLog(msg, level=level))

    def log_plan_inputs(self, data: mujoco.MjData, i: int) -> None:
        """Log what the planner sees of object ``i``: its box, ground and candidate edges."""
        scene = self.scene
        obj = scene.objects[i]
        X_WO = scene.object_pose(data, i)
        box = object_box(obj, X_WO)
        name = f"plan/{self.object_name(i)}"
        self.log_obb(f"{name}/obb", box)
        self.log_edges(
            f"{name}/ground_edges",
            box.edges[ground_edges(box, scene.table_z)],
            color=(255, 200, 0),
            radius=0.002,
        )
        cands = candidate_edges(box, obj.upright_axes_W(X_WO), scene.table_z)
        if cands:
            self.log_edges(
                f"{name}/candidate_edges",
                box.edges[[c.edge_index for c in cands]],
                color=(0, 200, 255),
                radius=0.003,
            )

    def log_look(self, data: mujoco.MjData, look: Look, beliefs: list[Belief | None]) -> None:
        """Log one look of depth perception at the current time (see the module docstring)."""
        self.set_time(float(data.time))
        for cam, depth in look.depth.items():
            self.rec.log(f"perception/{cam}/depth", rr.DepthImage(depth, meter=1.0))
        for i, b in enumerate(beliefs):
            name = f"perception/{self.object_name(i)}"
            true = object_box(self.scene.objects[i], self.scene.object_pose(data, i))
            self.log_obb(f"{name}/true_box", true, color=(160, 160, 160), radius=0.001)
            if b is None:
                self.rec.log(f"world/{name}/points", rr.Clear(recursive=False))
                continue
            pts = rr.Points3D(b.estimate.points, colors=[(0, 160, 255)], radii=[0.0015])
            self.rec.log(f"world/{name}/points", pts)
            self.log_obb(f"{name}/estimated_box", object_box(b.spec, b.X_WO), color=(255, 0, 200))

    def log_plan_result(self, plan: PivotPlan, trace: Trace | None) -> None:
        """Log a pivot plan (chosen edge, screw axis, planned paths) and, when it was executed,
        the actual paths and the position errors against the plan on the ``sim_time`` line."""
        name = f"plan/{self.object_name(plan.object_index)}"
        screw = plan.screw
        self.log_edges(
            f"{name}/chosen_edge",
            np.array([[screw.point - 0.05 * screw.u, screw.point + 0.05 * screw.u]]),
            color=(255, 0, 0),
            radius=0.005,
        )
        self.log_screw_axis(f"{name}/screw_axis", screw.point, screw.u, 0.15)
        self.log_path(f"{name}/planned_tcp", plan.X_WG_path[:, :3, 3], color=(0, 255, 0))
        self.log_path(f"{name}/planned_object", plan.X_WO_path[:, :3, 3], color=(255, 128, 0))
        if trace is None or not trace.t:
            return
        t, X_WG, X_WO = trace.arrays()
        self.log_path(f"{name}/actual_tcp", X_WG[:, :3, 3], color=(0, 120, 0))
        self.log_path(f"{name}/actual_object", X_WO[:, :3, 3], color=(160, 60, 0))
        X_WG_plan, X_WO_plan = plan.planned_poses_at(t)
        series = self.object_name(plan.object_index)
        err_O = np.linalg.norm(X_WO[:, :3, 3] - X_WO_plan[:, :3, 3], axis=1)
        err_G = np.linalg.norm(X_WG[:, :3, 3] - X_WG_plan[:, :3, 3], axis=1)
        for k in range(len(t)):
            self.set_time(float(t[k]))
            self.log_scalars(
                {
                    f"{series}/height_planned_m": float(X_WO_plan[k, 2, 3]),
                    f"{series}/height_actual_m": float(X_WO[k, 2, 3]),
                    f"{series}/position_error_m": float(err_O[k]),
                    f"{series}/tcp_error_m": float(err_G[k]),
                }
            )

    def close(self) -> None:
        """Flush and close the file (idempotent)."""
        if self._closed:
            return
        self.rec.flush()
        self.rec.disconnect()
        self._closed = True

    def __enter__(self) -> RolloutRecorder:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


def rerun_executable() -> str:
    """The Rerun viewer executable: the one installed next to this Python, else on PATH."""
    local = Path(sys.executable).parent / "rerun"
    if local.exists():
        return str(local)
    found = shutil.which("rerun")
    if found is None:
        raise RuntimeError("the rerun executable was found neither next to Python nor on PATH")
    return found


def verify_recording(path: str | Path) -> None:
    """Check an ``.rrd`` file with ``rerun rrd verify``.

    Raises:
        RuntimeError: If the file is missing, or the check fails (with its output).
    """
    if not Path(path).is_file():
        raise RuntimeError(f"no recording at {path}")
    cmd = [rerun_executable(), "rrd", "verify", str(path)]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=120, check=False)
    if res.returncode != 0:
        raise RuntimeError(f"rerun rrd verify {path} failed:\n{res.stdout}\n{res.stderr}")
