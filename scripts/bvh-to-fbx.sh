#!/usr/bin/env bash
# BVH to FBX through Blender's own BVH importer and FBX exporter, headless:
#   scripts/bvh-to-fbx.sh IN.bvh OUT.fbx [UNIT]
# UNIT is the BVH's length unit (m, cm, mm, in or ft; default cm, as chor
# writes and as the CMU files are). The FBX is in metres, its animation baked
# on every frame. Needs Blender (apt-get install blender); CHOR_BLENDER picks
# another Blender binary.
# Exit codes: 0 written, 2 bad arguments or input, 3 no Blender, 1 Blender failed.
set -euo pipefail

usage() { echo "usage: $0 IN.bvh OUT.fbx [m|cm|mm|in|ft]" >&2; exit 2; }
fail() { echo "bvh-to-fbx: $*" >&2; exit 2; }

[ $# -ge 2 ] && [ $# -le 3 ] || usage
in=$1 out=$2 unit=${3:-cm}
case $unit in
  m) metres=1 ;; cm) metres=0.01 ;; mm) metres=0.001 ;; in) metres=0.0254 ;; ft) metres=0.3048 ;;
  *) fail "unknown length unit '$unit' (use m, cm, mm, in or ft)" ;;
esac
[ -f "$in" ] || fail "$in: no such file"
[ -r "$in" ] || fail "$in: not readable"
[ "$(awk 'NF { print $1; exit }' "$in")" = HIERARCHY ] || fail "$in: not a BVH file (it does not start with HIERARCHY)"
out_dir=$(dirname -- "$out")
[ -e "$out_dir" ] || fail "$out: folder $out_dir does not exist"
[ -d "$out_dir" ] || fail "$out: $out_dir is not a folder"
[ ! -d "$out" ] || fail "$out: is a folder"
[ ! -e "$out" ] || [ -w "$out" ] || fail "$out: exists and is not writable"

# Blender writes the FBX itself; a temporary name first, so a failed run
# leaves no half-written OUT behind. Made before Blender is looked for: every
# bad argument is refused (exit 2) on a machine without Blender too.
script=$(dirname -- "$(readlink -f -- "$0")")/blender/bvh_to_fbx.py
tmp=$(mktemp "$out_dir/.bvh-to-fbx.XXXXXX.fbx" 2>/dev/null) || fail "$out: cannot write in folder $out_dir"
trap 'rm -f "$tmp"' EXIT

blender=${CHOR_BLENDER:-blender}
if ! command -v "$blender" >/dev/null 2>&1; then
  echo "bvh-to-fbx: Blender not found ($blender): install it with apt-get install blender" >&2
  exit 3
fi
if ! log=$("$blender" -b --factory-startup -noaudio --python-exit-code 1 --python "$script" -- \
           "$(readlink -f -- "$in")" "$(readlink -f -- "$tmp")" "$metres" 2>&1); then
  echo "$log" >&2
  echo "bvh-to-fbx: Blender failed to convert $in (its output is above)" >&2
  exit 1
fi
chmod "$(printf '%o' $((0666 & ~$(umask))))" "$tmp"  # mktemp's 0600 -> the usual mode
mv -f "$tmp" "$out" || { echo "bvh-to-fbx: $out: cannot write it" >&2; exit 2; }
trap - EXIT
echo "bvh-to-fbx: wrote $out"
