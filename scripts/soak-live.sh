#!/usr/bin/env bash
# A long live run (issue 31's targets): chor replay loops salsa/02's leader at
# 60 fps over loopback into chor live with the shipped partner model for
# SECONDS (default 600: ten minutes), with a share FAULTS of the frames
# lost, duplicated, late or corrupted (default 0); prints the stats and fails
# unless at least 98 % of the frames taken were answered and live ended well.
#   scripts/soak-live.sh [SECONDS] [FAULTS] [MODEL]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-600}
faults=${2:-0}
model=${3:-models/salsa-duet}
data=${CHOR_DATA:-../shared/data}
out=$(mktemp -d)
sink_pid=
trap '[ -n "$sink_pid" ] && kill $sink_pid 2>/dev/null; rm -rf "$out"' EXIT
port=$((20000 + RANDOM % 20000)) sink=$((port + 1))
/usr/bin/python3 -c '
import socket, sys
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM); s.bind(("127.0.0.1", int(sys.argv[1])))
while True: s.recv(65536)' $sink &
sink_pid=$!
./build/chor live --model "$model" --listen 127.0.0.1:$port --osc 127.0.0.1:$sink --seconds $((seconds + 3)) \
  --stats "$out/stats.json" -q &
live=$!
sleep 1.5  # the model loads and the socket binds before the first frame
./build/chor replay "$data/cmu-dance/salsa/02.bvh" --fps-in 60 --rate 60 --loop --seconds "$seconds" \
  --faults "$faults" --seed 7 --osc 127.0.0.1:$port -q
wait $live
/usr/bin/python3 - "$out/stats.json" "$model" "$seconds" "$faults" <<'PY'
import json, sys
s = json.load(open(sys.argv[1])); l = s["latency_ms"]
share = s["frames_out"] / max(1, s["frames_in"])
print(f"{sys.argv[2]} 60 fps, {sys.argv[3]} s, faults {sys.argv[4]}: in {s['frames_in']}  answered {s['frames_out']} "
      f"({100 * share:.2f} %)  dropped {s['dropped_in']}  malformed {s['malformed_in']}  "
      f"latency ms p50 {l['p50']:.3f}  p99 {l['p99']:.3f}  max {l['max']:.3f}")
sys.exit(0 if share >= 0.98 else 1)
PY
