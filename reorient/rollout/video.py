"""Offscreen MP4 rendering of a rollout with ``mujoco.Renderer``.

MuJoCo chooses its OpenGL backend from ``MUJOCO_GL`` when it is first imported; on a machine
without a display that must be ``egl`` (or ``osmesa``), which ``python -m reorient`` sets before
importing anything else (:func:`reorient.config.select_offscreen_gl`). Other programs (a
notebook, a script) call that function first, or set the variable themselves.

Without a GPU the frames are drawn by Mesa's software rasteriser (llvmpipe), and the cost of a
frame is set by the Panda's visual meshes (about 400,000 vertices), not by the image size; see
docs/history.md, Video render rate. So a video is drawn at a modest rate, without shadows,
reflections or multisampling, in a thread of its own while the physics goes on (MuJoCo releases
the GIL while it steps and renders).
"""

from __future__ import annotations

import os
import queue
import threading
from pathlib import Path

import imageio_ffmpeg
import mujoco
import numpy as np

from reorient.sim.scene import Scene

#: Frames per second of simulated time in a rollout video.
VIDEO_FPS = 15
#: Frame size of a rollout video [px]: width, height.
VIDEO_SIZE = (480, 360)
#: Frames waiting to be drawn before the physics waits for the renderer.
QUEUE_FRAMES = 30


class FrameRenderer:
    """Draws the scene from the default camera (in front of the robot and to its right, high
    enough to see the whole workspace around the base), without shadows or reflections.

    It holds an OpenGL context, which is bound to the thread that made it: make it, call it and
    close it in one thread.

    Args:
        scene: The scene.
        width: Frame width [px].
        height: Frame height [px].
        samples: Multisampling (antialiasing) samples per pixel; 0 draws frames about 1.6 times
            faster in software, 4 is MuJoCo's default.
    """

    def __init__(
        self,
        scene: Scene,
        width: int = VIDEO_SIZE[0],
        height: int = VIDEO_SIZE[1],
        samples: int = 0,
    ) -> None:
        self.model = scene.model
        default = self.model.vis.quality.offsamples
        self.model.vis.quality.offsamples = samples  # read when the context is made
        try:
            self.renderer = mujoco.Renderer(self.model, height, width)
        except Exception as err:  # no GL context: say how to get one, not just what failed
            raise RuntimeError(
                f"cannot render offscreen with MUJOCO_GL={os.environ.get('MUJOCO_GL', '')!r} "
                f"({type(err).__name__}: {err}); set MUJOCO_GL=egl (or osmesa) before the first "
                "'import mujoco', e.g. with reorient.config.select_offscreen_gl()"
            ) from err
        finally:
            self.model.vis.quality.offsamples = default
        for flag in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION):
            self.renderer.scene.flags[flag] = 0
        self.camera = mujoco.MjvCamera()
        self.camera.lookat[:] = (0.25, 0.0, 0.0)
        self.camera.distance, self.camera.azimuth, self.camera.elevation = 2.1, 160.0, -50.0

    def __call__(self, data: mujoco.MjData) -> np.ndarray:
        """The frame for ``data`` (its positions computed: after a step or ``mj_forward``), an
        RGB array of shape (height, width, 3)."""
        self.renderer.update_scene(data, self.camera)
        return np.ascontiguousarray(self.renderer.render())

    def close(self) -> None:
        self.renderer.close()


class VideoRecorder:
    """A per-step callback that renders a frame every ``1 / fps`` of simulated time.

    The callback only copies the state; a worker thread sets it in a data of its own, draws it
    with a :class:`FrameRenderer` and encodes it, so rendering overlaps the physics. When
    frames come faster than they are drawn, the callback waits (at most ``QUEUE_FRAMES`` are
    held).

    Args:
        scene: The scene.
        path: Output ``.mp4`` path (parent folders are created).
        fps: Frames per second of simulated time.
        width: Frame width [px].
        height: Frame height [px].

    Raises:
        RuntimeError: No OpenGL context could be made (the message says how to get one).
    """

    def __init__(
        self,
        scene: Scene,
        path: str | Path,
        fps: int = VIDEO_FPS,
        width: int = VIDEO_SIZE[0],
        height: int = VIDEO_SIZE[1],
    ) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.period = 1.0 / fps
        self.next_time = 0.0
        self.frames = 0
        self._scene, self._size, self._fps = scene, (width, height), fps
        self._queue: queue.Queue[np.ndarray | None] = queue.Queue(maxsize=QUEUE_FRAMES)
        self._error: BaseException | None = None
        ready = threading.Event()
        self._thread = threading.Thread(
            target=self._work, args=(ready,), name="reorient-video", daemon=True
        )
        self._thread.start()
        ready.wait()
        if self._error is not None:
            self._thread.join()
            raise self._error

    def __call__(self, data: mujoco.MjData) -> None:
        if data.time + 1e-9 < self.next_time:
            return
        self.next_time += self.period
        if self._error is not None:
            self.close()  # raises the worker's error
        self._queue.put(data.qpos.copy())
        self.frames += 1

    def _work(self, ready: threading.Event) -> None:
        try:
            render = FrameRenderer(self._scene, *self._size)
        except BaseException as err:
            self._error = err
            ready.set()
            return
        ready.set()
        model = self._scene.model
        writer = None
        try:
            data = mujoco.MjData(model)
            writer = imageio_ffmpeg.write_frames(
                str(self.path), self._size, fps=self._fps, macro_block_size=1, quality=7
            )
            writer.send(None)
            while (qpos := self._queue.get()) is not None:
                data.qpos[:] = qpos
                mujoco.mj_kinematics(model, data)  # all that drawing the bodies needs
                mujoco.mj_camlight(model, data)
                writer.send(render(data))
        except BaseException as err:  # the encoder's too: the physics thread must never block
            self._error = err
            while self._queue.get() is not None:  # let the physics thread go on to close()
                pass
        finally:
            if writer is not None:
                writer.close()
            render.close()

    def close(self) -> None:
        """Draw the frames still waiting, finish the file (idempotent) and raise any error the
        worker met."""
        if self._thread.is_alive():
            self._queue.put(None)
            self._thread.join()
        if self._error is not None:
            err, self._error = self._error, None
            raise RuntimeError(f"video {self.path}: {err}") from err
