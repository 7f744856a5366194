#!/usr/bin/env bash
# Live latency (issue 31): chor replay streams salsa/02's leader over loopback
# into chor live, which answers with a partner model; each run's --stats give
# the frames in and answered and the latency from a frame's arrival to its
# answer's send (p50, p99, max). At 30 and 60 fps, for models/salsa-duet (3x256,
# m 8: the S size) and a partner model of the paper's size (3x1024, m 20,
# trained one step: its weights do not change its time), made once into
# out/bench-live-P, and the shipped solo model, models/cmu-dance (3x256, m 8),
# shadowing the leader. The answers go to a UDP sink that reads and drops them.
#   scripts/bench-live.sh [SECONDS [MODEL:MODE ...]]   (default 60 per run, all three)
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
shift || true
data=${CHOR_DATA:-../shared/data}
out=$(mktemp -d)
sink_pid=
trap '[ -n "$sink_pid" ] && kill $sink_pid 2>/dev/null; rm -rf "$out"' EXIT
[ -f out/couples/corpus.json ] ||
  ./build/chor import --couples "$data/cmu-dance/salsa" --fps-in 60 -o out/couples --force --quiet
big=out/bench-live-P
runs=("$@")
[ ${#runs[@]} -gt 0 ] || runs=(models/salsa-duet:partner $big:partner models/cmu-dance:shadow)
[[ " ${runs[*]} " != *" $big:"* ]] || [ -f $big/config.json ] ||
  ./build/chor train out/couples -o $big --partner --follower-velocity leader --layers 3 --hidden 1024 --mixtures 20 \
    --steps 1 --val-every 1 --checkpoint-every 1 --force --quiet > /dev/null
port=$((20000 + RANDOM % 20000)) sink=$((port + 1))
/usr/bin/python3 -c '
import socket, sys
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM); s.bind(("127.0.0.1", int(sys.argv[1])))
while True: s.recv(65536)' $sink &
sink_pid=$!
for run in "${runs[@]}"; do
  model=${run%:*} mode=${run##*:}
  for fps in 30 60; do
    ./build/chor live --model $model --mode $mode --listen 127.0.0.1:$port --osc 127.0.0.1:$sink --seconds $((seconds + 3)) \
      --stats "$out/stats.json" -q &
    live=$!
    sleep 1.5  # the model loads and the socket binds before the first frame
    ./build/chor replay "$data/cmu-dance/salsa/02.bvh" --fps-in 60 --rate $fps --loop --seconds $seconds \
      --osc 127.0.0.1:$port -q
    wait $live
    /usr/bin/python3 - "$out/stats.json" "$model ($mode)" $fps <<'PY'
import json, sys
s = json.load(open(sys.argv[1])); l = s["latency_ms"]
print(f"{sys.argv[2]:30s} {sys.argv[3]:>3s} fps  in {s['frames_in']:6d}  answered {s['frames_out']:6d} "
      f"({100 * s['frames_out'] / max(1, s['frames_in']):5.1f} %)  dropped {s['dropped_in']}  malformed {s['malformed_in']}  "
      f"latency ms p50 {l['p50']:.3f}  p99 {l['p99']:.3f}  max {l['max']:.3f}")
PY
  done
done
