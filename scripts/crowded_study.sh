#!/usr/bin/env bash
# The crowded study (issue 25): 200 random scenes, objects 5 mm apart at least, both grasp models.
#   OUT/crowded/four  100 scenes of four objects: cuboid, cylinder, bottle, tomato_soup_can
#   OUT/crowded/five  100 scenes of five: the four and a second cuboid
# Usage: bash scripts/crowded_study.sh [OUT]   (OUT defaults to data/results; WORKERS=2 by default)
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-data/results}
WORKERS=${WORKERS:-2}
PY=${PY:-.venv/bin/python}
common=(--mode both --min-gap 0.005 --trials 100 --seed 3 --workers "$WORKERS" --no-progress
        --no-plots)
"$PY" -m reorient evaluate "${common[@]}" --objects cuboid,cylinder,bottle,tomato_soup_can \
  --out "$OUT/crowded/four"
"$PY" -m reorient evaluate "${common[@]}" --objects cuboid,cylinder,bottle,tomato_soup_can,cuboid \
  --out "$OUT/crowded/five"
