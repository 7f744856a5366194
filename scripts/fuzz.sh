#!/usr/bin/env bash
# Runs each fuzzer for SECONDS (default 30), seeded with the shared recordings
# (copied into a scratch folder, never into the repo). Needs build-fuzz.
# A crash fails the script and leaves its input in build-fuzz/artifacts/.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-30}
data=${CHOR_DATA:-../shared/data}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/bvh" "$work/csv" "$work/npy" "$work/safetensors" build-fuzz/artifacts
cp "$data/cmu-dance/standard.bvh" "$work/bvh/"
# Heads of real dance files: the full files are megabytes, beyond -max_len.
for f in "$data"/cmu-dance/salsa/01.bvh "$data"/cmu-dance/indian/04.bvh; do
  head -c 60000 "$f" > "$work/bvh/head-$(basename "$(dirname "$f")")-$(basename "$f")"
done
for f in "$data"/kinect-v2/*.csv; do head -c 30000 "$f" > "$work/csv/$(basename "$f")"; done
python3 - "$work/npy/seed.npy" <<'PY'
import struct, sys
header = "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }"
header += " " * ((64 - (10 + len(header) + 1) % 64) % 64) + "\n"
data = struct.pack("<6f", 0, 1, 2, 3, 4, 5)
open(sys.argv[1], "wb").write(b"\x93NUMPY\x01\x00" + struct.pack("<H", len(header)) + header.encode() + data)
PY
python3 - "$work/safetensors/seed.safetensors" <<'PY'
import json, struct, sys
header = json.dumps({"w": {"dtype": "F32", "shape": [2, 3], "data_offsets": [0, 24]},
                     "c": {"dtype": "U8", "shape": [4], "data_offsets": [24, 28]},
                     "__metadata__": {"format": "seed"}}, separators=(",", ":"))
header += " " * (-len(header) % 8)
data = struct.pack("<6f", 0, 1, 2, 3, 4, 5) + bytes([0, 1, 2, 3])
open(sys.argv[1], "wb").write(struct.pack("<Q", len(header)) + header.encode() + data)
PY
run() {
  local target=$1 dir=$2 max_len=$3
  echo "fuzz: $target for ${seconds}s"
  ./build-fuzz/fuzz/"$target" "$dir" -max_total_time="$seconds" -max_len="$max_len" -rss_limit_mb=2048 \
    -timeout=10 -print_final_stats=0 -artifact_prefix=build-fuzz/artifacts/ 2>&1 | tail -n 3
}
run fuzz_bvh "$work/bvh" 65536
run fuzz_kinect_csv "$work/csv" 32768
run fuzz_npy "$work/npy" 4096
run fuzz_safetensors "$work/safetensors" 4096
