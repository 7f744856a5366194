#!/usr/bin/env bash
# Layers.TheCheckRefusesInferenceReadingTraining: scripts/check_layers.sh
# fails, naming the file, line and both layers, on a tree whose generate
# layer includes the training layer, and passes the same tree without it.
#   tests/layers/check_layers_refuses.sh CHECK_LAYERS_SCRIPT
set -euo pipefail
check=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$tmp/src/model" "$tmp/src/train" "$tmp/src/generate"
echo '#include "model/run_folder.hpp"' >"$tmp/src/train/trainer.cpp"
printf '#include <vector>\n#include "model/model.hpp"\n' >"$tmp/src/generate/generate.cpp"
bash "$check" "$tmp/src" >/dev/null || { echo "FAIL: a tree within its layers is refused"; exit 1; }
echo '#include "train/run_folder.hpp"' >>"$tmp/src/generate/generate.cpp"
if out=$(bash "$check" "$tmp/src"); then echo "FAIL: generate including train passed: $out"; exit 1; fi
grep -q 'generate/generate.cpp:3: generate includes train' <<<"$out" || { echo "FAIL: the refusal does not name it: $out"; exit 1; }
mkdir -p "$tmp/src/newlayer"
out=$(bash "$check" "$tmp/src") && { echo "FAIL: a folder in no layer passed"; exit 1; }
grep -q 'src/newlayer is in no layer' <<<"$out" || { echo "FAIL: the unplaced folder is not named: $out"; exit 1; }
echo "ok: refused generate -> train and an unplaced folder, naming them"
