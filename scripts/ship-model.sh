#!/usr/bin/env bash
# Reproduces the small models shipped in the repository, bit for bit on this
# machine kind (same BLAS, 2 threads); elsewhere equal up to rounding. Each is
# the run's config, metrics, log and best checkpoint, copied into models/NAME.
#   scripts/ship-model.sh        models/cmu-dance, the default model: grounded coordinates,
#                                absolute target, 6,000 steps, then 1,000 steps of auto-conditioning
#                                (N = 4, lr 3e-4) from its best weights. Teacher-forced NLL per frame:
#                                -112.9 on training windows, -47.4 on held-out ones (gap 65.5)
#   scripts/ship-model.sh augmented  out/ship-aug-run only (not shipped): the same with augmented
#                                training clips (mirror, yaw, tempo; 3,000 + 500 steps). Its validation
#                                NLL is far better (-69.6 against -39.0), but it moves at 1.8x real
#                                dance's speed and its feet skate in 34 % of frames (README, Quality)
#   scripts/ship-model.sh delta  out/ship-delta only (not shipped): the earlier default (world
#                                coordinates, delta target, 1,500 steps); it breaks its skeleton within seconds
#   scripts/ship-model.sh mse    models/cmu-dance-mse: the paper's Figure 3 baseline, an MSE LSTM
#                                (world coordinates, 3x256, 1,500 steps), for scripts/quality.sh
#   scripts/ship-model.sh duet   models/salsa-duet: the partner model of issue 16 for the CMU salsa
#                                couples (chor import --couples; 3x256, m 8, root-relative, the follower's
#                                velocity relative to its leader's; mirror and yaw augmentation; 3,000
#                                steps, then 1,000 auto-conditioned), and
#                                out/duet-zeroed, its baseline 1 (the leader zeroed), trained alike;
#                                then chor eval --duet of the two, out/duet-eval.json
#   scripts/ship-model.sh paper  models/cmu-dance-paper: the paper's plain setup at this machine's size
#                                (world coordinates, absolute target, no augmentation, 3x256, m 8,
#                                1,500 steps), for scripts/quality.sh
#   scripts/ship-model.sh vocabulary  models/cmu-vocabulary: issue 32's movement vocabulary (chor train
#                                --vocabulary: 1-s phrases, codes of 16, a 2x128 decoder, m 8, beta 0.5,
#                                free bits 1; a delta target; the decoder reads noisy frames, --input-noise 1, so that it
#                                must read its codes; 4,000 steps, 48 symbols), then chor eval --vocabulary,
#                                out/vocabulary-eval.json
set -euo pipefail
cd "$(dirname "$0")/.."
data=${CHOR_DATA:-../shared/data}
out=${CHOR_OUT:-out}
which=${1:-default}
export OMP_NUM_THREADS=2
if [ "$which" != duet ]; then
  ./build/chor import "$data/cmu-dance/salsa" "$data/cmu-dance/indian" "$data/cmu-dance/martial" \
    --fps-in salsa=60 --fps 30 --skeleton kinect25 --val-fraction 0.1 -o "$out/corpus" --force --quiet
fi
model=(--layers 3 --hidden 256 --mixtures 8 --seq 64 --batch 16 --seed 1 --checkpoint-every 500)

ship() {  # ship RUN NAME
  rm -rf "models/$2.tmp" && mkdir -p "models/$2.tmp/checkpoints"
  cp "$1/config.json" "$1/metrics.json" "$1/log.jsonl" "models/$2.tmp/"
  cp -r "$1/checkpoints/best" "models/$2.tmp/checkpoints/best"
  for f in vocabulary.json vocabulary.npy; do [ ! -f "$1/$f" ] || cp "$1/$f" "models/$2.tmp/"; done
  rm -rf "models/$2" && mv "models/$2.tmp" "models/$2"
  du -sh "models/$2"
}

# The salsa couples' partner model and its baseline 1 (the same model, its
# leader zeroed), each 3,000 steps from scratch, then 1,000 auto-conditioned.
duet() {
  ./build/chor import --couples "$data/cmu-dance/salsa" --fps-in 60 -o "$out/couples" --force --quiet
  partner=(--partner --augment mirror,yaw --follower-velocity leader --force --quiet)
  for input in observed zeroed; do
    ./build/chor train "$out/couples" -o "$out/duet-$input-base" "${partner[@]}" --leader-input $input \
      --steps 3000 --val-every 500
    ./build/chor train "$out/couples" -o "$out/duet-$input" "${partner[@]}" --leader-input $input \
      --init "$out/duet-$input-base" --auto-condition 4 --lr 3e-4 --steps 1000 --val-every 250
  done
  ship "$out/duet-observed" salsa-duet
  ./build/chor eval --duet --model models/salsa-duet --baseline "$out/duet-zeroed" --corpus "$out/couples" \
    --seconds 60 -o "$out/duet-eval.json"
}

case "$which" in
  default)
    ./build/chor train "$out/corpus" -o "$out/ship-base" --force --quiet "${model[@]}" --preset chor \
      --steps 6000 --target absolute --coords grounded --augment none --val-every 500
    ./build/chor train "$out/corpus" -o "$out/ship-run" --force --quiet "${model[@]}" --preset chor \
      --steps 1000 --target absolute --coords grounded --augment none --val-every 250 \
      --init "$out/ship-base" --auto-condition 4 --lr 3e-4
    ship "$out/ship-run" cmu-dance ;;
  augmented)
    augment=(--preset chor --target absolute --coords root-relative --augment mirror,yaw,tempo)
    ./build/chor train "$out/corpus" -o "$out/ship-aug-base" --force --quiet "${model[@]}" "${augment[@]}" \
      --steps 3000 --val-every 250
    ./build/chor train "$out/corpus" -o "$out/ship-aug-run" --force --quiet "${model[@]}" "${augment[@]}" \
      --steps 500 --val-every 100 --init "$out/ship-aug-base" --auto-condition 4 --lr 3e-4 ;;
  delta)
    ./build/chor train "$out/corpus" -o "$out/ship-delta" --force --quiet "${model[@]}" --preset paper \
      --steps 1500 --target delta --val-every 250 ;;
  mse)
    ./build/chor train "$out/corpus" -o "$out/ship-mse" --force --quiet "${model[@]}" --preset paper \
      --steps 1500 --loss mse --val-every 250
    ship "$out/ship-mse" cmu-dance-mse ;;
  paper)
    ./build/chor train "$out/corpus" -o "$out/ship-paper" --force --quiet "${model[@]}" --preset paper \
      --steps 1500 --val-every 250
    ship "$out/ship-paper" cmu-dance-paper ;;
  duet) duet ;;
  vocabulary)
    ./build/chor train "$out/corpus" -o "$out/ship-vocabulary" --force --quiet --vocabulary --layers 2 --hidden 128 \
      --mixtures 8 --batch 16 --seed 1 --latent 16 --beta 0.5 --free-bits 1 --target delta --input-noise 1 --steps 4000 \
      --val-every 500 --checkpoint-every 500
    ship "$out/ship-vocabulary" cmu-vocabulary
    ./build/chor eval --vocabulary --model models/cmu-vocabulary --corpus "$out/corpus" -o "$out/vocabulary-eval.json" ;;
  *) echo "usage: scripts/ship-model.sh [default|augmented|delta|mse|paper|duet|vocabulary]" >&2; exit 2 ;;
esac
