#!/usr/bin/env bash
# The learned critic (issue 26): its training data, the critic, its held-out metrics and the
# side-by-side runs with it on the randomised and crowded studies' own scenes.
#   OUT/critic/data/{randomized,crowded,ycb}  learning records on seeds no study uses (20, 21, 22)
#   OUT/critic/critic.joblib                  the critic trained on all three
#   OUT/critic/cv/critic_report.json          cross-validated by scene, and each kind left out
#   OUT/critic/randomized                     the randomised study's 300 scenes (seed 2), --critic
#   OUT/critic/crowded/{four,five}            the crowded study's 200 scenes (seed 3), --critic
#   OUT/critic/held_out/critic_report.json    the critic on the records of those unseen seeds
# The timing pair (60 randomised scenes without and with the critic) is a study of its own,
# scripts/critic_timing.sh, run by scripts/studies.py with the other timings on an idle machine.
# Each folder keeps its records column by column (candidates.npz); candidates.jsonl, the same
# records line by line and 20 times larger, is removed once the npz is written, and the rows are
# gzipped at the end.
# Usage: bash scripts/critic_study.sh [OUT]   (OUT defaults to data/results; WORKERS=2 by default)
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-data/results}/critic
WORKERS=${WORKERS:-2}
PY=${PY:-.venv/bin/python}
common=(--mode both --workers "$WORKERS" --no-progress)
rand=(--randomize data/randomize/isaaclab_like.toml)
crowd=(--min-gap 0.005)
four=cuboid,cylinder,bottle,tomato_soup_can

dataset() {  # dataset OUT_DIR ARGS...: the learning records, kept as candidates.npz only
  local dir=$1
  shift
  "$PY" -m reorient dataset "${common[@]}" "$@" --out "$dir"
  rm -f "$dir/candidates.jsonl"
}

dataset "$OUT/data/randomized" "${rand[@]}" --objects cuboid,cylinder,bottle --trials 150 --seed 20
dataset "$OUT/data/crowded" "${crowd[@]}" --objects "$four,cuboid" --trials 60 --seed 21
dataset "$OUT/data/ycb" --initial stable --trials 60 --seed 22 \
  --objects sugar_box,tomato_soup_can,potted_meat_can,bleach_cleanser
# Trained and judged from inside OUT, so that the critic and its reports name their data by
# paths relative to it (not by the staging folder scripts/studies.py runs the study in).
PY_ABS="$(cd "$(dirname "$PY")" && pwd)/$(basename "$PY")"
data=(--data data/randomized --data data/crowded --data data/ycb)
(cd "$OUT" && "$PY_ABS" -m reorient train "${data[@]}" --out critic.joblib)
(cd "$OUT" && "$PY_ABS" -m reorient report-critic "${data[@]}" --out cv)

critic=(--critic "$OUT/critic.joblib")
dataset "$OUT/randomized" "${critic[@]}" "${rand[@]}" --objects cuboid,cylinder,bottle \
  --trials 300 --seed 2
dataset "$OUT/crowded/four" "${critic[@]}" "${crowd[@]}" --objects "$four" --trials 100 --seed 3
dataset "$OUT/crowded/five" "${critic[@]}" "${crowd[@]}" --objects "$four,cuboid" --trials 100 \
  --seed 3
(cd "$OUT" && "$PY_ABS" -m reorient report-critic --critic critic.joblib --data randomized \
  --data crowded/four --data crowded/five --out held_out)
# The rows are kept gzipped (read_rows reads trials.jsonl.gz where trials.jsonl is missing).
find "$OUT" -name trials.jsonl -exec gzip -f -n {} \;
