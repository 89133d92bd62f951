"""Write a scene file of objects lying radially: each object's upright axis along the line from
the robot base through it (pointing away or toward the base, by a coin), one object per scene.

These are the rigid grasp's hardest poses: the pivot's end puts the hand far out, pointing back.
The kinds take turns (cuboid, cylinder, bottle), their sizes drawn as in the random scenes, the
positions uniform over the sampled region. Evaluate them with either path search::

    .venv/bin/python scripts/radial_scenes.py --trials 30 --seed 0 --out runs/radial.json
    .venv/bin/python -m reorient evaluate --mode rigid --scene runs/radial.json \\
        --out runs/radial_local
    .venv/bin/python -m reorient evaluate --mode rigid --scene runs/radial.json \\
        --path-search grid --out runs/radial_grid
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from reorient.geometry.objects import OBJECT_KINDS
from reorient.sim.sampling import PlacedObject, lying_pose, sample_position, sample_scene
from reorient.sim.scene_file import write_scene_file


def radial(placed: PlacedObject, rng: np.random.Generator) -> PlacedObject:
    """``placed``'s object lying at a random place of the region, its upright axis radial."""
    xy = sample_position(rng)
    away = np.arctan2(xy[1], xy[0]) + (0.0 if rng.random() < 0.5 else np.pi)
    up = placed.spec.upright_axes_W(lying_pose(placed.spec, 0.0, xy))[0]
    yaw = np.degrees(away - np.arctan2(up[1], up[0]))
    return PlacedObject(placed.spec, lying_pose(placed.spec, float(yaw), xy))


def main() -> int:
    p = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    p.add_argument("--trials", type=int, default=30, help="scenes, one object each")
    p.add_argument("--seed", type=int, default=0, help="seed of the sizes and places")
    p.add_argument("--out", type=Path, required=True, help="the scene file to write (.json)")
    args = p.parse_args()
    rng = np.random.default_rng(args.seed)
    kinds = [OBJECT_KINDS[i % len(OBJECT_KINDS)] for i in range(args.trials)]
    scenes = [[radial(sample_scene([k], rng)[0], rng)] for k in kinds]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    write_scene_file(scenes, args.out)
    print(f"wrote {args.out}: {args.trials} scenes of one radially lying object ({args.seed=})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
