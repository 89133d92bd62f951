#!/usr/bin/env bash
# Regenerate the committed unknown-object study (about 20 minutes on 2 cores):
#   data/results/unknown_object/<set>/   the first 60 slip scenes of
#                                        data/results/any_object_depth/<set> (seed 0, --initial
#                                        stable, the overhead depth camera at 1 mm noise,
#                                        geometric segmentation), the scans' kinds hidden from the
#                                        robot (unknown:<kind>): each is planned from the hull of
#                                        what the overhead camera and a wrist-camera look from
#                                        above see of it, stood on its tallest face, and judged on
#                                        the true object
#   sets: boxes (sugar_box, tomato_soup_can, potted_meat_can), flat (pudding_box, gelatin_box,
#   bleach_cleanser) and primitives (cuboid and cylinder known, the bottle unknown)
# Then: python scripts/perception_table.py data/results/any_object_depth data/results/unknown_object \
#           --names known,unknown
# Usage: bash scripts/unknown_object_study.sh [OUT]   (OUT defaults to data/results; WORKERS=2)
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-data/results}
WORKERS=${WORKERS:-2}
PY=${PY:-.venv/bin/python}
common=(--mode slip --initial stable --trials 60 --seed 0 --workers "$WORKERS" --no-progress
        --no-plots --perception depth --depth-noise 1 --segmentation geometric)
source scripts/any_object_sets.sh
run_sets "$OUT/unknown_object" "unknown:" "${common[@]}"
