#!/usr/bin/env bash
# Regenerate the committed any-object study (about 15 minutes on 2 cores):
#   data/results/any_object/<set>/   100 random scenes per grasp model, seed 0, three YCB scans
#                                    per scene, each resting on one of its resting poses drawn by
#                                    probability (--initial stable: upside down, flat and upright
#                                    included), planned through its pivot graph
#   sets: boxes (sugar_box, tomato_soup_can, potted_meat_can), flat (pudding_box, gelatin_box,
#   bleach_cleanser) and primitives (cuboid, cylinder, bottle: the three kinds of the other
#   studies, from any resting pose)
# Then: python scripts/any_object_table.py data/results/any_object   (the README's table)
# Usage: bash scripts/any_object_study.sh [OUT]   (OUT defaults to data/results; WORKERS=2)
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-data/results}
WORKERS=${WORKERS:-2}
PY=${PY:-.venv/bin/python}
common=(--mode both --initial stable --trials 100 --seed 0 --workers "$WORKERS" --no-progress
        --no-plots)
source scripts/any_object_sets.sh
run_sets "$OUT/any_object" "" "${common[@]}"
