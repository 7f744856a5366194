#!/usr/bin/env bash
# The house's layers (docs/ARCHITECTURE.md, "Layers"), checked by the tests
# (Layers.*): a file in src/LAYER includes only its own layer's headers and
# those of the layers below it. train and generate are siblings: inference
# never reads the training layer; what both need (run folders, a partner's
# frame encoding) lives in model, below both.
#   scripts/check_layers.sh [SRC_DIR]
set -euo pipefail
src=${1:-"$(dirname "$0")/../src"}

# LAYER: the layers it may include besides itself, lowest first.
declare -A below=(
  [common]=""
  [motion]="common"
  [nn]="common motion"
  [model]="common motion nn"
  [train]="common motion nn model"
  [generate]="common motion nn model"
  [eval]="common motion nn model train generate"
  [render]="common motion nn model train generate eval"
  [serve]="common motion nn model train generate eval render"
  [cli]="common motion nn model train generate eval render serve"
  [python]="common motion nn model train generate eval render"
)

status=0
for dir in "$src"/*/; do
  layer=$(basename "$dir")
  if [ -z "${below[$layer]+set}" ]; then
    echo "src/$layer is in no layer: give it its place in scripts/check_layers.sh and docs/ARCHITECTURE.md"
    status=1
    continue
  fi
  allowed=" $layer ${below[$layer]} "
  # Every quoted include naming a folder: "LAYER/file.hpp".
  while IFS=: read -r file line text; do
    used=$(sed -E 's/^[[:space:]]*#[[:space:]]*include[[:space:]]*"([^/"]+)\/.*/\1/' <<<"$text")
    [ -n "${below[$used]+set}" ] || continue  # not a layer of src (a test's or a library's folder)
    if [[ "$allowed" != *" $used "* ]]; then
      echo "  ${file#"$src"/}:$line: $layer includes $used (${text#*#}); $layer may include only: ${below[$layer]:-nothing}"
      status=1
    fi
  done < <(grep -rnE '^[[:space:]]*#[[:space:]]*include[[:space:]]*"[^/"]+/' "$dir" --include='*.cpp' --include='*.hpp' || true)
done
[ $status -eq 0 ] && echo "check_layers: every layer includes only the layers below it"
exit $status
