#!/usr/bin/env bash
# Runs each fuzzer for SECONDS (default 60), two at a time (one per core),
# seeded with the shared recordings (copied into a scratch folder, never into
# the repo), and prints each one's executions. Needs build-fuzz.
# A crash fails the script and leaves its input in build-fuzz/artifacts/.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
data=${CHOR_DATA:-../shared/data}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/bvh" "$work/csv" "$work/npy" "$work/safetensors" "$work/studio" "$work/osc" "$work/tmp" build-fuzz/artifacts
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
# OSC as fuzz_osc reads it: a layout byte (0 chor, 1 KinectV2-OSC), then records of [sender][size, 2 bytes
# LE][datagram]; the datagrams are Kinect25 frames as chor's sender bundles them (generate/osc_sender.hpp),
# two in order, one repeated, one from another sender; or KinectV2-OSC's joints, a datagram each, two bodies.
python3 - "$work/osc" <<'PY'
import struct, sys
JOINTS = ["SpineBase", "SpineMid", "Neck", "Head", "ShoulderLeft", "ElbowLeft", "WristLeft", "HandLeft",
          "ShoulderRight", "ElbowRight", "WristRight", "HandRight", "HipLeft", "KneeLeft", "AnkleLeft", "FootLeft",
          "HipRight", "KneeRight", "AnkleRight", "FootRight", "SpineShoulder", "HandTipLeft", "ThumbLeft",
          "HandTipRight", "ThumbRight"]
def s(text):
    b = text.encode() + b"\0"
    return b + b"\0" * (-len(b) % 4)
def message(path, types, *args):
    body = b"".join(struct.pack(">i" if t == "i" else ">f", a) for t, a in zip(types, args))
    return s(path) + s("," + types) + body
def frame(index):
    parts = [message("/chor/v1/frame", "ifi", index, index / 30, 1)]
    parts += [message("/chor/v1/joint/" + j, "fff", 0.1 * k, 1.0, 0.01 * index) for k, j in enumerate(JOINTS)]
    return b"#bundle\0" + struct.pack(">II", 0, 1) + b"".join(struct.pack(">i", len(p)) + p for p in parts)
def record(sender, datagram):
    return bytes([sender]) + struct.pack("<H", len(datagram)) + datagram
open(sys.argv[1] + "/stream", "wb").write(b"\0" + record(0, frame(0)) + record(0, frame(1)) + record(0, frame(1)) + record(1, frame(2)))
open(sys.argv[1] + "/one", "wb").write(b"\0" + record(0, frame(7)))
def kinect(body, k):
    return b"".join(record(0, message("/bodies/%d/joints/%s" % (body, j), "fff", 0.1 * n, 1.0, 2.0 + 0.01 * k))
                    for n, j in enumerate(JOINTS)) + record(0, s("/bodies/%d/hands/Left" % body) + s(",ss") + s("Open") + s("High"))
open(sys.argv[1] + "/kinect", "wb").write(b"\1" + kinect(72057594037930000, 0) + kinect(72057594037930000, 1) + kinect(5, 2))
PY
# Requests as fuzz_studio reads them: a method byte (0 GET, 1 POST, 2 DELETE), the path, the query, the body.
seed_request() { printf "\\x$1%s\n%s\n%s" "$3" "$4" "$5" > "$work/studio/$2"; }
seed_request 00 status /api/status "" ""
seed_request 00 files /api/files "" ""
seed_request 00 clip /api/clip "path=data/cmu-dance/salsa/01.bvh&fps=60" ""
seed_request 00 outside /api/clip "path=sessions-root/../secret.txt" ""
seed_request 00 index / "" ""
seed_request 01 generate /api/generate "" \
  '{"prime": {"path": "data/cmu-dance/salsa/01.bvh", "begin": 0, "end": 30, "fps": 60}, "frames": 2, "sigma_schedule": "0:1,1:0.5"}'
seed_request 01 session /api/sessions "" \
  '{"name": "s", "mode": "alternating", "phrase": {"path": "data/cmu-dance/salsa/01.bvh", "begin": 0, "end": 30, "fps": 60}}'
seed_request 01 continue /api/sessions/s/continue "" '{"frames": 2, "variations": 1}'
seed_request 00 export /api/export "session=s&format=bvh" ""
seed_request 02 cancel /api/jobs/1 "" ""

# Prints "TARGET: N executions in S s" (or the crash) into $work/TARGET.log.
fuzz() {
  local target=$1 dir=$2 max_len=$3 log="$work/$1.log"
  if ./build-fuzz/fuzz/"$target" "$dir" -max_total_time="$seconds" -max_len="$max_len" -rss_limit_mb=2048 \
      -timeout=10 -print_final_stats=1 -artifact_prefix=build-fuzz/artifacts/ > "$log" 2>&1; then
    echo "fuzz: $target: $(sed -n 's/^stat::number_of_executed_units: *//p' "$log") executions in ${seconds} s"
  else
    echo "fuzz: $target FAILED"; tail -n 40 "$log"; return 1
  fi
}
export CHOR_FUZZ_DATA=$(cd "$data" && pwd) CHOR_FUZZ_MODEL=$PWD/models/cmu-dance CHOR_FUZZ_ASSETS=$PWD/web
fuzz fuzz_bvh "$work/bvh" 65536 & a=$!
fuzz fuzz_kinect_csv "$work/csv" 32768 & b=$!
wait $a; wait $b
fuzz fuzz_npy "$work/npy" 4096 & a=$!
fuzz fuzz_safetensors "$work/safetensors" 4096 & b=$!
wait $a; wait $b
# The studio writes its sessions and its outside file under $work.
OMP_NUM_THREADS=1 TMPDIR="$work/tmp" fuzz fuzz_studio "$work/studio" 8192 & a=$!
fuzz fuzz_osc "$work/osc" 8192 & b=$!
wait $a; wait $b
