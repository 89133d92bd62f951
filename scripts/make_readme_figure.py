"""Draw the picture at the top of the README: four moments of one slip pivot, side by side.

One scene holds the seed report's box (70 mm across the pivot edge, 100 mm tall as it lies,
250 mm long) lying on its side in front of the robot. :func:`reorient.rollout.episode.run_scene`
pivots it in ``slip`` mode (the fingers hold it by friction and it turns in the grasp) while a
per-step callback keeps a copy of the joint state every 10 ms of simulated time. After
the run the four moments are chosen from the executed pivot's times (``pivot_trace.t``): the
hand coming down before the grasp, a third and two thirds of the pivot, and after the release.
Each is restored with ``mujoco.mj_forward`` and drawn by the renderer of the project's own video
writer, :class:`reorient.rollout.video.FrameRenderer` (shadows and reflections off, 4 samples
per pixel), with its camera aimed at the box. The frames are joined into one PNG with few
colours, so that the file stays small.

Rendering is offscreen (EGL or OSMesa) when there is no display:
:func:`reorient.config.select_offscreen_gl` runs before anything imports MuJoCo.

Usage::

    .venv/bin/python scripts/make_readme_figure.py                  # writes docs/slip_pivot.png
    .venv/bin/python scripts/make_readme_figure.py --out /tmp/p.png --width 400 --height 400
"""

from __future__ import annotations

from reorient.config import select_offscreen_gl

select_offscreen_gl()  # before the first 'import mujoco'

import argparse  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import matplotlib  # noqa: E402

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from reorient.geometry.objects import ObjectSpec  # noqa: E402
from reorient.rollout.episode import run_scene  # noqa: E402
from reorient.rollout.video import FrameRenderer  # noqa: E402
from reorient.sim.sampling import PlacedObject, lying_pose  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
#: The seed report's box [m]: across the pivot edge, tall as it lies, long.
BOX = (0.07, 0.10, 0.25)
#: Simulated time between two kept joint states [s].
KEEP_EVERY = 0.01


class StateKeeper:
    """A per-step callback that keeps ``(time, qpos)`` every ``KEEP_EVERY`` of simulated time."""

    def __init__(self) -> None:
        self.times: list[float] = []
        self.qpos: list[np.ndarray] = []
        self.next_time = 0.0

    def __call__(self, data: mujoco.MjData) -> None:
        if data.time + 1e-9 < self.next_time:
            return
        self.next_time = data.time + KEEP_EVERY
        self.times.append(float(data.time))
        self.qpos.append(data.qpos.copy())

    def at(self, t: float) -> np.ndarray:
        """The kept joint state nearest to simulated time ``t``."""
        return self.qpos[int(np.argmin(np.abs(np.asarray(self.times) - t)))]


def parse_args() -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", type=Path, default=REPO / "docs" / "slip_pivot.png", help="PNG path")
    p.add_argument("--width", type=int, default=300, help="width of one frame [px]")
    p.add_argument("--height", type=int, default=300, help="height of one frame [px]")
    p.add_argument("--yaw", type=float, default=0.0, help="yaw of the lying box [deg]")
    p.add_argument("--x", type=float, default=0.5, help="box centre, x [m]")
    p.add_argument("--y", type=float, default=0.05, help="box centre, y [m]")
    p.add_argument("--before", type=float, default=1.0, help="first frame: s before the pivot")
    p.add_argument("--after", type=float, default=2.0, help="last frame: s after the pivot")
    p.add_argument("--distance", type=float, default=0.95, help="camera distance [m]")
    p.add_argument("--azimuth", type=float, default=165.0, help="camera azimuth [deg]")
    p.add_argument("--elevation", type=float, default=-15.0, help="camera elevation [deg]")
    p.add_argument("--lift", type=float, default=0.14, help="look this far above the box [m]")
    p.add_argument("--colors", type=int, default=64, help="palette size of the PNG")
    return p.parse_args()


def save_png(image: np.ndarray, path: Path, colors: int) -> None:
    """Write ``image`` (h, w, 3) uint8 with a palette of ``colors`` (Pillow, from matplotlib)."""
    from PIL import Image  # matplotlib's own dependency

    path.parent.mkdir(parents=True, exist_ok=True)
    if colors <= 0:
        plt.imsave(path, image)
        return
    pal = Image.fromarray(image).quantize(colors, method=Image.Quantize.MEDIANCUT, dither=0)
    pal.save(path, optimize=True)


def main() -> None:
    args = parse_args()
    wall0 = time.perf_counter()
    spec = ObjectSpec.cuboid(*BOX)
    X_WO = lying_pose(spec, args.yaw, [args.x, args.y])  # body y vertical, long side flat
    keeper = StateKeeper()
    result = run_scene([PlacedObject(spec, X_WO)], mode="slip", callbacks=[keeper])
    obj = result.objects[0]
    if obj.pivot_trace is None or not obj.pivot_trace.t:
        raise SystemExit(f"no pivot was executed: {obj.failure} {obj.detail}")
    t0, t1 = obj.pivot_trace.t[0], obj.pivot_trace.t[-1]
    moments = [t0 - args.before, t0 + (t1 - t0) / 3, t0 + 2 * (t1 - t0) / 3, t1 + args.after]

    scene = result.scene
    data = scene.make_data()
    render = FrameRenderer(scene, args.width, args.height, samples=4)
    cam = render.camera
    goal = obj.X_WO_goal if obj.X_WO_goal is not None else obj.X_WO_initial
    middle = 0.5 * (obj.X_WO_initial[:3, 3] + goal[:3, 3])  # between lying and standing
    cam.lookat[:] = middle + np.array([0.0, 0.0, args.lift])
    cam.distance, cam.azimuth, cam.elevation = args.distance, args.azimuth, args.elevation
    frames = []
    for t in moments:
        data.qpos[:] = keeper.at(t)
        mujoco.mj_forward(scene.model, data)
        frames.append(render(data))
    render.close()
    save_png(np.concatenate(frames, axis=1), args.out, args.colors)
    print(
        f"{args.out}: {args.out.stat().st_size / 1024:.0f} KB, {len(frames)} frames at "
        + ", ".join(f"{t:.2f}" for t in moments)
        + f" s (pivot {t0:.2f}-{t1:.2f} s, {obj.theta_deg:.0f} deg, "
        + f"{'success' if obj.metrics and obj.metrics.success else obj.failure or 'failed'}); "
        + f"{time.perf_counter() - wall0:.1f} s wall"
    )


if __name__ == "__main__":
    main()
