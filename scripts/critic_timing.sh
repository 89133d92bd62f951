#!/usr/bin/env bash
# The critic's timing pair: 60 of the randomised study's scenes (seed 2) planned without and
# with the committed critic (data/results/critic/critic.joblib), one run right after the other,
# so that their planning times compare on one machine in one state. scripts/studies.py runs it
# with the other timings, on a machine with nothing else running.
#   OUT/critic_timing/without   evaluate, the planner alone
#   OUT/critic_timing/with      the same scenes with --critic
# Usage: bash scripts/critic_timing.sh [OUT]   (OUT defaults to data/results; WORKERS=2 and
#        CRITIC=data/results/critic/critic.joblib by default)
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-data/results}/critic_timing
WORKERS=${WORKERS:-2}
PY=${PY:-.venv/bin/python}
CRITIC=${CRITIC:-data/results/critic/critic.joblib}
timing=(--mode both --workers "$WORKERS" --no-progress --no-plots
        --randomize data/randomize/isaaclab_like.toml --trials 60 --seed 2)
"$PY" -m reorient evaluate "${timing[@]}" --out "$OUT/without"
"$PY" -m reorient evaluate "${timing[@]}" --critic "$CRITIC" --out "$OUT/with"
# The rows are kept gzipped (read_rows reads trials.jsonl.gz where trials.jsonl is missing).
find "$OUT" -name trials.jsonl -exec gzip -f -n {} \;
