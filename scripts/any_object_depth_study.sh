#!/usr/bin/env bash
# Regenerate the committed any-object study planned from the depth camera (about 15 minutes on
# 2 cores):
#   data/results/any_object_depth/<set>/   the slip scenes of data/results/any_object/<set> (100
#                                          random scenes, seed 0, --initial stable), planned from
#                                          the overhead depth camera (1 mm noise at 1 m, geometric
#                                          segmentation; a wrist-camera look where a pivot needs
#                                          it), every scan registered against its mesh
# Then: python scripts/perception_table.py data/results/any_object data/results/any_object_depth
# Usage: bash scripts/any_object_depth_study.sh [OUT]   (OUT defaults to data/results; WORKERS=2)
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-data/results}
WORKERS=${WORKERS:-2}
PY=${PY:-.venv/bin/python}
common=(--mode slip --initial stable --trials 100 --seed 0 --workers "$WORKERS" --no-progress
        --no-plots --perception depth --depth-noise 1 --segmentation geometric)
source scripts/any_object_sets.sh
run_sets "$OUT/any_object_depth" "" "${common[@]}"
