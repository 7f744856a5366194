#!/usr/bin/env bash
# The main job: import the shared CMU dance into a corpus and print its summary.
# (Later: train a model on it, generate continuations and render them.)
set -euo pipefail
cd "$(dirname "$0")/.."
data=${CHOR_DATA:-../shared/data}
out=${CHOR_OUT:-out}
mkdir -p "$out"
# The salsa files' header says 120 fps; they are 60 fps (see ../shared/data/README.md).
./build/chor import "$data/cmu-dance/salsa" "$data/cmu-dance/indian" "$data/cmu-dance/martial" \
  --fps-in salsa=60 --fps 30 --skeleton kinect25 --val-fraction 0.1 -o "$out/corpus" --force --quiet
