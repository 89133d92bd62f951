"""Perception accuracy and time on random scenes: the overhead camera's estimates against the
true poses, per object class, segmenter and depth noise.

Each scene is drawn like an evaluation's (``sample_scene(..., scene_rng(seed, i))``), settled
with the arm at home, rendered once per noise level, and estimated with both segmenters
(:func:`reorient.perception.estimate.estimate_objects`). Prints, per class: objects found (an
object is missed when no estimate lies within 5 cm of its box centre: occluded by the arm or a
neighbour, or off the image), median centre, yaw, up-axis and largest-extent errors, and the
time of a perception step per object (render + estimate, one process).

Usage::

    .venv/bin/python scripts/perception_accuracy.py --scenes 30 --seed 4 --noise 0,1,3
"""

from __future__ import annotations

import argparse
import time

from reorient.config import select_offscreen_gl

select_offscreen_gl()  # before MuJoCo is imported: offscreen rendering without a display

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from reorient.geometry.objects import OBJECT_KINDS  # noqa: E402
from reorient.perception.depth import DepthNoise  # noqa: E402
from reorient.perception.estimate import (  # noqa: E402
    SEGMENTERS,
    estimate_errors,
    estimate_objects,
    match_estimates,
)
from reorient.rollout.controller import settle  # noqa: E402
from reorient.sim.cameras import CAMERA_RESOLUTION  # noqa: E402
from reorient.sim.sampling import sample_scene, scene_rng  # noqa: E402
from reorient.sim.scene import build_scene  # noqa: E402


def main() -> int:
    p = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    p.add_argument("--scenes", type=int, default=20)
    p.add_argument("--seed", type=int, default=4)
    p.add_argument("--noise", default="0,1,3", help="depth noise at 1 m [mm], comma-separated")
    args = p.parse_args()
    noises = [float(v) for v in args.noise.split(",")]
    stats: dict[tuple, list] = {}
    found: dict[tuple, list[bool]] = {}
    times: list[float] = []
    w, h = CAMERA_RESOLUTION["overhead"]
    for i in range(args.scenes):
        placed = sample_scene(list(OBJECT_KINDS), scene_rng(args.seed, i))
        scene = build_scene([q.spec for q in placed], [q.X_WO for q in placed])
        data = scene.make_data()
        settle(scene, data)
        with mujoco.Renderer(scene.model, height=h, width=w) as renderer:
            for mm in noises:
                for seg in SEGMENTERS:
                    rng = np.random.default_rng([args.seed, i, int(mm * 10)])
                    t0 = time.perf_counter()
                    est = estimate_objects(scene, data, renderer, DepthNoise(mm * 1e-3), rng,
                                           segmenter=seg)  # fmt: skip
                    matched = match_estimates(scene, data, est)
                    errs = [None if e is None else estimate_errors(
                        scene.objects[k], scene.object_pose(data, k), e, scene.table_z)
                        for k, e in enumerate(matched)]  # fmt: skip
                    times.append((time.perf_counter() - t0) / len(placed))
                    for k, err in enumerate(errs):
                        key = (mm, seg, scene.objects[k].kind)
                        found.setdefault(key, []).append(err is not None)
                        if err is not None:
                            stats.setdefault(key, []).append(err)
    print(f"{args.scenes} scenes, seed {args.seed}; overhead camera {w} x {h}")
    print(f"{'noise':>5} {'segmenter':9} {'object':8} {'found':>7} {'centre mm':>9} "
          f"{'yaw deg':>7} {'up deg':>6} {'extent mm':>9}  (medians)")  # fmt: skip
    for key in sorted(found):
        mm, seg, kind = key
        rows = stats.get(key, [])

        def med(name: str, scale: float = 1.0, rows: list = rows) -> str:
            return f"{scale * np.median([r[name] for r in rows]):.1f}" if rows else "-"

        print(f"{mm:5.1f} {seg:9} {kind:8} {sum(found[key]):3d}/{len(found[key]):<3d} "
              f"{med('est_center_error_m', 1e3):>9} {med('est_yaw_error_deg'):>7} "
              f"{med('est_up_error_deg'):>6} {med('est_extent_error_m', 1e3):>9}")  # fmt: skip
    print(f"perception step per object: median {1e3 * np.median(times):.0f} ms "
          f"(render + estimate, one process)")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
