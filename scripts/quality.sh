#!/usr/bin/env bash
# The quality benchmark (issue 13): does the shipped model stay dance for
# every minute of a 30-minute generation? Trains nothing. Imports the CMU
# corpus if out/corpus is missing, runs chor eval over held-out primes with
# variations, writes out/quality/quality.json and quality.png and prints every
# target: the model's figure, real held-out dance's, the target, met or not
# (overall and in every minute) and the worst minute; before them, issue 30's
# realism figures: a classifier two-sample test (generated 2-s windows against
# real held-out ones, overall and per feature group, beside the training clips
# against the same windows), a foot on the floor, root height, knee bend, jerk.
#
#   scripts/quality.sh
#
# Environment (all optional):
#   CHOR_QUALITY_MODEL     the run measured                 (models/cmu-dance, the default model)
#   CHOR_QUALITY_FLAGS     its sampling flags for chor eval (none: chor eval's defaults, rigid
#                          with correlated noise and breathing widths; "--no-rigid --noise-frames 0
#                          --sigma-schedule ''" for the paper's)
#   CHOR_QUALITY_BASELINE  an MSE LSTM run (chor train --loss mse): the FID targets against it
#                          (models/cmu-dance-mse; "none" leaves it out)
#   CHOR_QUALITY_PAPER     an MDN run trained in world coordinates (the paper's plain setup),
#                          sampled unbiased: the FID targets against it (models/cmu-dance-paper; "none")
#   CHOR_QUALITY_PRIMES, CHOR_QUALITY_VARIATIONS, CHOR_QUALITY_SECONDS   (3, 2, 1800)
#   CHOR_QUALITY_OUT       output folder                    (out/quality)
set -euo pipefail
cd "$(dirname "$0")/.."
data=${CHOR_DATA:-../shared/data}
corpus=${CHOR_CORPUS:-out/corpus}
model=${CHOR_QUALITY_MODEL:-models/cmu-dance}
flags=${CHOR_QUALITY_FLAGS:-}
baseline=${CHOR_QUALITY_BASELINE:-models/cmu-dance-mse}
paper=${CHOR_QUALITY_PAPER:-models/cmu-dance-paper}
primes=${CHOR_QUALITY_PRIMES:-3}
variations=${CHOR_QUALITY_VARIATIONS:-2}
seconds=${CHOR_QUALITY_SECONDS:-1800}
out=${CHOR_QUALITY_OUT:-out/quality}
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-2}

if [[ ! -f "$corpus/corpus.json" ]]; then
  ./build/chor import "$data/cmu-dance/salsa" "$data/cmu-dance/indian" "$data/cmu-dance/martial" \
    --fps-in salsa=60 --fps 30 --skeleton kinect25 --val-fraction 0.1 -o "$corpus" --force --quiet
fi

comparisons=()
[[ "$baseline" != none ]] && comparisons+=(--baseline "$baseline")
[[ "$paper" != none ]] && comparisons+=(--paper "$paper")

mkdir -p "$out"
start=$(date +%s)
# shellcheck disable=SC2086  # the flags are words
./build/chor eval --model "$model" --corpus "$corpus" --primes "$primes" --variations "$variations" \
  --seconds "$seconds" $flags "${comparisons[@]}" -q -o "$out/quality.json" > "$out/eval.txt"
./build/chor plot quality "$out/quality.json" -o "$out/quality.png" -q > /dev/null
elapsed=$(( $(date +%s) - start ))

echo "chor quality: $model, ${flags:-default sampling}; $primes prime(s) x $variations variation(s) x $seconds s ($(date +%F), ${elapsed} s)"
# The realism table (issue 30: the classifier test, grounding) and the targets table are the last sections of
# chor eval's report.
sed -n '/^realism (/,$p' "$out/eval.txt" | grep -v '^wrote '

echo "wrote $out/quality.json, $out/quality.png (the whole report: $out/eval.txt)"
