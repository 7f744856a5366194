#!/usr/bin/env bash
# Reproduces the small models shipped in the repository, bit for bit on this
# machine kind (same BLAS, 2 threads); elsewhere equal up to rounding. Each is
# the run's config, metrics, log and best checkpoint, copied into models/NAME.
#   scripts/ship-model.sh        models/cmu-dance, the default model: root-relative coordinates,
#                                absolute target, training clips augmented (mirrored, turned,
#                                tempo +-10 %), 3,000 steps, then 500 steps of auto-conditioning
#                                (N = 4, lr 3e-4) from its best weights
#   scripts/ship-model.sh delta  models/cmu-dance-delta, the earlier default (world coordinates,
#                                delta target, 1,500 steps): it breaks its skeleton within seconds
#   scripts/ship-model.sh long   models/cmu-dance-long, for long generation: root-relative
#                                coordinates, absolute target, 6,000 steps, then 1,000 steps
#                                of auto-conditioning (N = 4, lr 3e-4) from its best weights
set -euo pipefail
cd "$(dirname "$0")/.."
data=${CHOR_DATA:-../shared/data}
out=${CHOR_OUT:-out}
which=${1:-default}
export OMP_NUM_THREADS=2
./build/chor import "$data/cmu-dance/salsa" "$data/cmu-dance/indian" "$data/cmu-dance/martial" \
  --fps-in salsa=60 --fps 30 --skeleton kinect25 --val-fraction 0.1 -o "$out/corpus" --force --quiet
model=(--layers 3 --hidden 256 --mixtures 8 --seq 64 --batch 16 --seed 1 --checkpoint-every 500)

ship() {  # ship RUN NAME
  rm -rf "models/$2.tmp" && mkdir -p "models/$2.tmp/checkpoints"
  cp "$1/config.json" "$1/metrics.json" "$1/log.jsonl" "models/$2.tmp/"
  cp -r "$1/checkpoints/best" "models/$2.tmp/checkpoints/best"
  rm -rf "models/$2" && mv "models/$2.tmp" "models/$2"
  du -sh "models/$2"
}

case "$which" in
  default)
    augment=(--coords root-relative --target absolute --augment mirror,yaw,tempo)
    ./build/chor train "$out/corpus" -o "$out/ship-base" --force --quiet "${model[@]}" "${augment[@]}" \
      --steps 3000 --val-every 250
    ./build/chor train "$out/corpus" -o "$out/ship-run" --force --quiet "${model[@]}" "${augment[@]}" \
      --steps 500 --val-every 100 --init "$out/ship-base" --auto-condition 4 --lr 3e-4
    ship "$out/ship-run" cmu-dance ;;
  delta)
    ./build/chor train "$out/corpus" -o "$out/ship-delta" --force --quiet "${model[@]}" \
      --steps 1500 --target delta --val-every 250
    ship "$out/ship-delta" cmu-dance-delta ;;
  long)
    ./build/chor train "$out/corpus" -o "$out/ship-long-base" --force --quiet "${model[@]}" \
      --steps 6000 --target absolute --coords root-relative --val-every 500
    ./build/chor train "$out/corpus" -o "$out/ship-long-run" --force --quiet "${model[@]}" \
      --steps 1000 --target absolute --coords root-relative --val-every 250 \
      --init "$out/ship-long-base" --auto-condition 4 --lr 3e-4
    ship "$out/ship-long-run" cmu-dance-long ;;
  *) echo "usage: scripts/ship-model.sh [default|long|delta]" >&2; exit 2 ;;
esac
