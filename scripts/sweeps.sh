#!/usr/bin/env bash
# Regenerate the committed one-factor sweeps (about 1 h 40 min on 2 cores):
#   data/results/sweeps/<factor>/  one-factor sweeps, 100 scenes per value, both grasp models
# (the randomised study, data/results/randomized, is its own entry of scripts/studies.py).
# Usage: bash scripts/sweeps.sh [OUT]   (OUT defaults to data/results; WORKERS=2 by default)
#
# The nominal value of every factor gives the same scenes and physics, so its evaluation runs
# once (OUT/sweeps/nominal) and is copied into each sweep as that factor's nominal point; the
# sweep command finds it finished there and runs only the other values. The sweeps' trials.jsonl
# are gzipped at the end (sweep.json and each value's summary.json hold the numbers).
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-data/results}
WORKERS=${WORKERS:-2}
PY=${PY:-.venv/bin/python}
TRIALS=100
SEED=1
common=(--mode both --objects cuboid,cylinder,bottle --trials "$TRIALS" --seed "$SEED"
        --workers "$WORKERS" --no-progress)

"$PY" -m reorient evaluate "${common[@]}" --out "$OUT/sweeps/nominal" --no-plots
sweep() {  # factor, nominal value, values
  local dir="$OUT/sweeps/$1"
  mkdir -p "$dir"
  if [ ! -e "$dir/$1=$2" ]; then cp -r "$OUT/sweeps/nominal" "$dir/$1=$2"; fi
  "$PY" -m reorient sweep "${common[@]}" --factor "$1" --values "$3" --out "$dir"
}
sweep pad_friction 1.5 0.2,0.3,0.5,0.8,1.5
sweep table_friction 0.6 0.1,0.3,0.6,1.2
sweep mass_scale 1 0.3,1,3
sweep size_scale 1 0.8,0.9,1,1.1,1.2
sweep actuator_gain_scale 1 0.3,1,3
rm -rf "$OUT/sweeps/nominal"
find "$OUT/sweeps" -name trials.jsonl -exec gzip -f {} \;
