"""Write a scene file of crowded pairs: two fallen objects lying parallel, ``--gap`` apart (their
footprints' gap), side by side or end to end (:func:`reorient.sim.sampling.sample_pair`).

The sampler's random scenes keep objects ``--min-gap`` apart at random places and headings, so
they seldom put two objects this close, flank to flank. The kinds take turns over the ordered
pairs of cuboid, cylinder and bottle; sizes are drawn as in the random scenes. Success against
the gap, both grasp models::

    for gap in 0.01 0.02 0.03; do
      .venv/bin/python scripts/crowded_pairs.py --gap $gap --layout side --trials 30 \\
          --seed 1 --out runs/pairs_side_$gap.json
      .venv/bin/python -m reorient evaluate --mode both --scene runs/pairs_side_$gap.json \\
          --out runs/pairs_side_$gap --workers 2
    done
"""

from __future__ import annotations

import argparse
import itertools
from pathlib import Path

from reorient.geometry.objects import OBJECT_KINDS
from reorient.sim.sampling import PAIR_LAYOUTS, sample_pair, scene_rng
from reorient.sim.scene_file import write_scene_file


def main() -> int:
    p = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    p.add_argument("--gap", type=float, required=True, help="gap between the footprints [m]")
    p.add_argument(
        "--layout", choices=PAIR_LAYOUTS, default="side", help="side by side or end to end"
    )
    p.add_argument("--trials", type=int, default=30, help="scenes, one pair each")
    p.add_argument("--seed", type=int, default=0, help="seed of the sizes and places")
    p.add_argument("--out", type=Path, required=True, help="the scene file to write (.json)")
    args = p.parse_args()
    pairs = list(itertools.product(OBJECT_KINDS, repeat=2))
    scenes = [
        sample_pair(pairs[i % len(pairs)], scene_rng(args.seed, i), args.gap, args.layout)
        for i in range(args.trials)
    ]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    write_scene_file(scenes, args.out)
    print(f"wrote {len(scenes)} {args.layout} pairs {1e3 * args.gap:g} mm apart to {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
