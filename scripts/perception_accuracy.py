"""Perception accuracy and time on random scenes: the robot's beliefs against the true poses, per
object class, segmenter and depth noise, as the rollout makes them.

Each scene is drawn like an evaluation's (``sample_scene(..., scene_rng(seed, i))``), settled,
the arm put in its look posture (:data:`reorient.sim.panda.LOOK_Q`), and looked at once per noise
level and segmenter with the rollout's :class:`reorient.perception.perceive.Perceiver` (the
overhead camera). Prints, per class: objects seen (an object is missed when no estimate lies
within 5 cm of its box centre: occluded by a neighbour, or off the image), median centre, yaw,
up-axis and largest-extent errors of the beliefs, the share whose up axis (a bottle's cap) is
within 30 deg of the truth, and the time of a perception step per object, in two parts: the
simulated camera's (render, the sensor's noise, the self-filter: what a real camera's driver hands
over) and perception's own (back-project, segment, fit, register; one process).

Usage::

    .venv/bin/python scripts/perception_accuracy.py --scenes 30 --seed 4 --noise 0,1,3
    .venv/bin/python scripts/perception_accuracy.py --initial stable --segmenters geometric \
        --noise 1 --objects sugar_box,tomato_soup_can,potted_meat_can
"""

from __future__ import annotations

import argparse
import time

from reorient.config import select_offscreen_gl

select_offscreen_gl()  # before MuJoCo is imported: offscreen rendering without a display

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from reorient.evaluation.stats import UP_RIGHT_DEG  # noqa: E402
from reorient.geometry.objects import OBJECT_KINDS  # noqa: E402
from reorient.perception.estimate import SEGMENTERS  # noqa: E402
from reorient.perception.perceive import Perceiver, PerceptionConfig, belief_errors  # noqa: E402
from reorient.rollout.controller import settle  # noqa: E402
from reorient.sim.panda import LOOK_Q  # noqa: E402
from reorient.sim.sampling import INITIAL_POSES, sample_scene, scene_rng  # noqa: E402
from reorient.sim.scene import build_scene  # noqa: E402


def main() -> int:
    p = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    p.add_argument("--scenes", type=int, default=20)
    p.add_argument("--seed", type=int, default=4)
    p.add_argument("--noise", default="0,1,3", help="depth noise at 1 m [mm], comma-separated")
    p.add_argument("--objects", default=",".join(OBJECT_KINDS), help="kinds, one of each a scene")
    p.add_argument("--initial", default="lying", choices=INITIAL_POSES,
                   help="how the objects are placed (as evaluate's --initial)")  # fmt: skip
    p.add_argument("--segmenters", default=",".join(SEGMENTERS), help="comma-separated")
    args = p.parse_args()
    noises = [float(v) for v in args.noise.split(",")]
    kinds = args.objects.split(",")
    segmenters = args.segmenters.split(",")
    stats: dict[tuple, list] = {}
    found: dict[tuple, list[bool]] = {}
    times: dict[tuple, list[float]] = {}
    for i in range(args.scenes):
        placed = sample_scene(kinds, scene_rng(args.seed, i), initial=args.initial)
        scene = build_scene([q.spec for q in placed], [q.X_WO for q in placed])
        data = scene.make_data()
        settle(scene, data)
        data.qpos[scene.arm_qpos_adr] = LOOK_Q
        mujoco.mj_forward(scene.model, data)
        for mm in noises:
            for seg in segmenters:
                config = PerceptionConfig("depth", seg, mm)
                rng = np.random.default_rng([args.seed, i, int(mm * 10)])
                perceiver = Perceiver(scene, config, rng, cameras=("overhead",))
                t0 = time.perf_counter()
                beliefs = perceiver.beliefs(data)
                total = time.perf_counter() - t0
                camera = perceiver.camera_seconds
                times.setdefault((mm, seg), []).append(
                    (camera / len(placed), (total - camera) / len(placed))
                )
                perceiver.close()
                for k, b in enumerate(beliefs):
                    key = (mm, seg, scene.objects[k].kind)
                    found.setdefault(key, []).append(b is not None)
                    if b is not None:
                        X = scene.object_pose(data, k)
                        stats.setdefault(key, []).append(
                            belief_errors(scene.objects[k], X, b, scene.table_z)
                        )
    print(
        f"{args.scenes} scenes, seed {args.seed}; the overhead camera, the arm in its look posture"
    )
    print(f"{'noise':>5} {'segmenter':9} {'object':15} {'seen':>7} {'centre mm':>9} "
          f"{'yaw deg':>7} {'up deg':>6} {'up right':>8} {'extent mm':>9} {'camera ms':>9} "
          f"{'perceive ms':>11}"
          "  (medians; ms per object)")  # fmt: skip
    for key in sorted(found):
        mm, seg, kind = key
        rows = stats.get(key, [])

        def med(name: str, scale: float = 1.0, rows: list = rows) -> str:
            return f"{scale * np.median([r[name] for r in rows]):.1f}" if rows else "-"

        right = np.mean([r["est_up_error_deg"] <= UP_RIGHT_DEG for r in rows]) if rows else np.nan
        camera_ms, perceive_ms = 1e3 * np.median(times[(mm, seg)], axis=0)
        print(f"{mm:5.1f} {seg:9} {kind:15} {sum(found[key]):3d}/{len(found[key]):<3d} "
              f"{med('est_center_error_m', 1e3):>9} {med('est_yaw_error_deg'):>7} "
              f"{med('est_up_error_deg'):>6} {100 * right:7.1f}% "
              f"{med('est_extent_error_m', 1e3):>9} {camera_ms:9.0f} "
              f"{perceive_ms:11.0f}")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
