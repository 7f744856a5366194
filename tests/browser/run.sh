#!/usr/bin/env bash
# Runs studio.mjs when its tools are here: Debian's chromium ($CHOR_CHROMIUM,
# else chromium on PATH), node and web/node_modules/playwright-core. Without
# them the test skips, saying what is missing (exit 77, ctest's SKIP_RETURN_CODE):
# scripts/setup.sh does not install chromium. CI sets CHOR_REQUIRE_CHROMIUM=1,
# which fails it instead.
#   run.sh CHOR MODEL DATA_DIR WEB_DIR SALSA_DIR
set -euo pipefail
[ $# -eq 5 ] || { echo "usage: $0 CHOR MODEL DATA_DIR WEB_DIR SALSA_DIR" >&2; exit 2; }
chor=$1 model=$2 data=$3 web=$4 salsa=$5
browser=${CHOR_CHROMIUM:-chromium}
missing=()
command -v "$browser" >/dev/null 2>&1 || missing+=("chromium ($browser; apt-get install chromium, or set CHOR_CHROMIUM)")
command -v node >/dev/null 2>&1 || missing+=("node (apt-get install nodejs)")
[ -d "$web/node_modules/playwright-core" ] || missing+=("$web/node_modules/playwright-core (npm ci --prefix web)")
if [ ${#missing[@]} -gt 0 ]; then
  if [ "${CHOR_REQUIRE_CHROMIUM:-}" = 1 ]; then
    printf 'CHOR_REQUIRE_CHROMIUM=1 but missing: %s\n' "${missing[@]}" >&2
    exit 1
  fi
  printf 'skipped: missing %s\n' "${missing[@]}"
  exit 77
fi
exec node "$(dirname -- "$0")/studio.mjs" "$chor" "$model" "$data" "$web" "$(command -v "$browser")" "$salsa"
