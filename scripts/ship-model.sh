#!/usr/bin/env bash
# Reproduces models/cmu-dance, the small model shipped in the repository:
# the main job's import and training (3x256 LSTM + MDN m 8, delta target,
# 1,500 steps, seed 1, 2 threads), then the run's config, metrics, log and
# best checkpoint copied into models/cmu-dance. Bit for bit on this machine
# kind (same BLAS, same thread count); elsewhere equal up to rounding.
set -euo pipefail
cd "$(dirname "$0")/.."
data=${CHOR_DATA:-../shared/data}
out=${CHOR_OUT:-out}
./build/chor import "$data/cmu-dance/salsa" "$data/cmu-dance/indian" "$data/cmu-dance/martial" \
  --fps-in salsa=60 --fps 30 --skeleton kinect25 --val-fraction 0.1 -o "$out/corpus" --force --quiet
OMP_NUM_THREADS=2 ./build/chor train "$out/corpus" -o "$out/ship-run" --force --quiet \
  --layers 3 --hidden 256 --mixtures 8 --seq 64 --batch 16 --steps 1500 --target delta \
  --val-every 250 --checkpoint-every 500 --seed 1
rm -rf models/cmu-dance.tmp && mkdir -p models/cmu-dance.tmp/checkpoints
cp "$out/ship-run/config.json" "$out/ship-run/metrics.json" "$out/ship-run/log.jsonl" models/cmu-dance.tmp/
cp -r "$out/ship-run/checkpoints/best" models/cmu-dance.tmp/checkpoints/best
rm -rf models/cmu-dance && mv models/cmu-dance.tmp models/cmu-dance
du -sh models/cmu-dance
