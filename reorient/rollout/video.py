"""Offscreen MP4 rendering of a rollout with ``mujoco.Renderer``.

MuJoCo chooses its OpenGL backend from ``MUJOCO_GL`` when it is first imported; on a machine
without a display that must be ``egl`` (or ``osmesa``), which ``python -m reorient`` sets before
importing anything else (:func:`reorient.config.select_offscreen_gl`). Other programs (a
notebook, a script) call that function first, or set the variable themselves.
"""

from __future__ import annotations

import os
from pathlib import Path

import imageio_ffmpeg
import mujoco
import numpy as np

from reorient.sim.scene import Scene


class VideoRecorder:
    """A per-step callback that renders a frame every ``1 / fps`` of simulated time.

    Shadows and reflections are off, since they make software rendering (llvmpipe) several times
    slower (see docs/history.md, Video render rate).

    Args:
        scene: The scene.
        path: Output ``.mp4`` path (parent folders are created).
        fps: Frames per second of simulated time.
        width: Frame width [px].
        height: Frame height [px].
    """

    def __init__(
        self, scene: Scene, path: str | Path, fps: int = 30, width: int = 640, height: int = 480
    ) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.period = 1.0 / fps
        self.next_time = 0.0
        try:
            self.renderer = mujoco.Renderer(scene.model, height, width)
        except Exception as err:  # no GL context: say how to get one, not just what failed
            raise RuntimeError(
                f"cannot render offscreen with MUJOCO_GL={os.environ.get('MUJOCO_GL', '')!r} "
                f"({type(err).__name__}: {err}); set MUJOCO_GL=egl (or osmesa) before the first "
                "'import mujoco', e.g. with reorient.config.select_offscreen_gl()"
            ) from err
        for flag in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION):
            self.renderer.scene.flags[flag] = 0
        self.camera = mujoco.MjvCamera()
        self.camera.lookat[:] = (0.45, 0.0, 0.1)
        self.camera.distance, self.camera.azimuth, self.camera.elevation = 1.5, 145.0, -28.0
        self.writer = imageio_ffmpeg.write_frames(
            str(self.path), (width, height), fps=fps, macro_block_size=1, quality=7
        )
        self.writer.send(None)
        self.frames = 0

    def __call__(self, data: mujoco.MjData) -> None:
        if data.time + 1e-9 < self.next_time:
            return
        self.next_time += self.period
        self.renderer.update_scene(data, self.camera)
        self.writer.send(np.ascontiguousarray(self.renderer.render()))
        self.frames += 1

    def close(self) -> None:
        """Finish the file (idempotent)."""
        if self.writer is not None:
            self.writer.close()
            self.writer = None
            self.renderer.close()
