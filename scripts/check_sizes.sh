#!/usr/bin/env bash
# The house's size limits, checked by the tests (Sizes.*): no function in src/
# over 80 lines, no source file over 600. Functions are measured by
# universal-ctags (its end: field), so lambdas count inside their function.
#   scripts/check_sizes.sh [SRC_DIR]
set -euo pipefail
src=${1:-"$(dirname "$0")/../src"}
max_function=80
max_file=600
command -v ctags >/dev/null || { echo "check_sizes: ctags not found (scripts/setup.sh installs universal-ctags)"; exit 1; }
ctags --version | grep -q "Universal Ctags" || { echo "check_sizes: ctags is not Universal Ctags"; exit 1; }

status=0
long_functions=$(ctags --fields=+ne --kinds-c++=f -R -f - "$src" |
  awk -F'\t' -v most=$max_function '{
    line = 0; end = 0
    for (i = 1; i <= NF; i++) {
      if ($i ~ /^line:/) line = substr($i, 6)
      if ($i ~ /^end:/) end = substr($i, 5)
    }
    if (end && end - line + 1 > most) printf "  %s:%d %s: %d lines\n", $2, line, $1, end - line + 1
  }')
if [ -n "$long_functions" ]; then
  echo "functions over $max_function lines:"
  echo "$long_functions"
  status=1
fi
long_files=$(find "$src" -name '*.cpp' -o -name '*.hpp' | sort | xargs wc -l |
  awk -v most=$max_file '$2 != "total" && $1 > most { printf "  %s: %d lines\n", $2, $1 }')
if [ -n "$long_files" ]; then
  echo "source files over $max_file lines:"
  echo "$long_files"
  status=1
fi
functions=$(ctags --fields=+ne --kinds-c++=f -R -f - "$src" | wc -l)
[ "$functions" -gt 100 ] || { echo "check_sizes: ctags found only $functions functions in $src"; exit 1; }
[ $status -eq 0 ] && echo "check_sizes: $functions functions, none over $max_function lines; no file over $max_file lines"
exit $status
