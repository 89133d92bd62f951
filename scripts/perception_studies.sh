#!/usr/bin/env bash
# Regenerate the committed perception results (about 40 minutes on 2 cores):
#   data/results/perception/             300 scenes, slip, planned from the overhead depth camera
#                                        (1 mm noise at 1 m, geometric segmentation); the same
#                                        scenes as data/results/study (seed 0), whose slip rows are
#                                        the ground-truth side of the README's table
#   data/results/perception_noise/<segmentation>_<mm>mm/
#                                        the first 50 of those scenes at depth noise 0, 1 and 3 mm
#                                        for both segmenters (geometric_1mm: the study's first 50)
# Usage: bash scripts/perception_studies.sh [OUT] [main|noise|all]   (OUT defaults to data/results,
#        the part to all; WORKERS=2)
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-data/results}
PART=${2:-all}  # main (the 300 scenes), noise (the noise grid) or all
WORKERS=${WORKERS:-2}
PY=${PY:-.venv/bin/python}
common=(--mode slip --objects cuboid,cylinder,bottle --seed 0 --workers "$WORKERS" --no-progress
        --no-plots --perception depth)

if [[ "$PART" != noise ]]; then
  "$PY" -m reorient evaluate "${common[@]}" --trials 300 --segmentation geometric \
      --depth-noise 1 --out "$OUT/perception"
fi
[[ "$PART" == main ]] && exit 0
for seg in geometric render; do
  for mm in 0 1 3; do
    dir="$OUT/perception_noise/${seg}_${mm}mm"
    "$PY" -m reorient evaluate "${common[@]}" --trials 50 --segmentation "$seg" \
        --depth-noise "$mm" --out "$dir"
  done
done
