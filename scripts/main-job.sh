#!/usr/bin/env bash
# The main job, end to end: import the shared CMU dance, train a small model
# (or take the one shipped in models/ with --shipped), continue a held-out
# phrase three ways as BVH and numpy files (rigid, with correlated sampling
# noise: chor generate's defaults), and evaluate the model.
#   scripts/main-job.sh [--shipped]
# Writes out/corpus, out/run and out/mse (unless --shipped), out/generated, out/eval.json.
# Smaller sizes, for a quick check (the docs test uses them): CHOR_MAIN_STEPS (training steps
# of each model, default 1500) and CHOR_MAIN_SECONDS (seconds of generation chor eval measures
# from each prime, default 60).
set -euo pipefail
cd "$(dirname "$0")/.."
data=${CHOR_DATA:-../shared/data}
out=${CHOR_OUT:-out}
shipped=models/cmu-dance
steps=${CHOR_MAIN_STEPS:-1500}
seconds=${CHOR_MAIN_SECONDS:-60}
[ "${1:-}" = "--shipped" ] && use_shipped=1 || use_shipped=0
mkdir -p "$out"

echo "== import"
# The salsa files' header says 120 fps; they are 60 fps (see ../shared/data/README.md).
./build/chor import "$data/cmu-dance/salsa" "$data/cmu-dance/indian" "$data/cmu-dance/martial" \
  --fps-in salsa=60 --fps 30 --skeleton kinect25 --val-fraction 0.1 -o "$out/corpus" --force --quiet

if [ $use_shipped = 1 ]; then
  run=$shipped
  comparisons=(--baseline models/cmu-dance-mse --paper models/cmu-dance-paper)
  echo "== using the shipped model $run (no training)"
else
  run=$out/run
  echo "== train (a few minutes on 2 cores; scripts/main-job.sh --shipped skips it)"
  # chor train's default recipe (--preset chor: root-relative coordinates,
  # augmented clips, 3x256, m 8), shorter than the shipped model's.
  OMP_NUM_THREADS=${OMP_NUM_THREADS:-2} ./build/chor train "$out/corpus" -o "$run" --force \
    --steps "$steps" --val-every 250 --checkpoint-every 500 --seed 1
  echo "== train the MSE-LSTM baseline of the paper's Figure 3 (world positions, same size and steps)"
  OMP_NUM_THREADS=${OMP_NUM_THREADS:-2} ./build/chor train "$out/corpus" -o "$out/mse" --force --quiet \
    --preset paper --hidden 256 --seq 64 --batch 16 --steps "$steps" --loss mse --val-every 250 \
    --checkpoint-every 500 --seed 1
  comparisons=(--baseline "$out/mse")
fi

echo "== generate: three continuations of a held-out phrase (indian/08 is a validation clip)"
./build/chor generate --model "$run" --prime "$data/cmu-dance/indian/08.bvh:0-1200" \
  --frames 300 --variations 3 --seed 1 --format bvh,npy -o "$out/generated"

echo "== evaluate"
./build/chor eval --model "$run" --corpus "$out/corpus" "${comparisons[@]}" --seed 1 --seconds "$seconds" -o "$out/eval.json"
echo "wrote $out/generated (BVH + numpy) and $out/eval.json"
