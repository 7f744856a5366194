#!/usr/bin/env bash
# Data-parallel training speed against the number of ranks on this machine
# (N = 1, 2), beside the PyTorch reference in the same run: one process with
# 2 threads (../shared/bench/peer.sh) and DistributedDataParallel over gloo
# with N processes of 1 thread (scripts/ddp_reference.py). Also the bytes each
# rank sums a step and how long the sums keep a step waiting.
#   scripts/bench-parallel.sh [S|M|P ...]      (default: S M)
# Needs build/chor built with MPI and the reference's packages (../shared/bench/peer.sh --install).
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/bench-configs.sh
configs=${*:-S M}
peer=${CHOR_PEER:-../shared/bench/peer.sh}
lib=/usr/lib/x86_64-linux-gnu
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
root=(); [ "$(id -u)" -eq 0 ] && root=(--allow-run-as-root)
chor() { env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE ./build/chor "$@"; }
mpi() { env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE mpirun "${root[@]}" -np "$@"; }
ddp() { env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE LD_LIBRARY_PATH=$lib/openblas-openmp \
          LD_PRELOAD=$lib/libtcmalloc_minimal.so.4 /usr/bin/python3 scripts/ddp_reference.py "$@"; }
for c in $configs; do
  args=$(reference_args "$c")
  chor bench --mode train --config "$c" --json | sed 's/^{/{"ranks": 1, /' | tee -a "$out/chor.jsonl"
  mpi 2 ./build/chor bench --mode train --config "$c" --json | tee -a "$out/chor.jsonl"
  mpi 2 ./build/chor bench --mode train --config "$c" --json --no-overlap | tee -a "$out/chor.jsonl"
  "$peer" --cell fused --mode train $args | sed "s/^{/{\"bench_config\": \"$c\", \"ranks\": 1, /" | tee -a "$out/peer.jsonl"
  ddp --ranks 2 $args | sed "s/^{/{\"bench_config\": \"$c\", /" | tee -a "$out/peer.jsonl"
done
/usr/bin/python3 - "$out/chor.jsonl" "$out/peer.jsonl" <<'PY'
import json, sys
chor = [json.loads(l) for l in open(sys.argv[1])]
peer = [json.loads(l) for l in open(sys.argv[2])]
print(f"\n{'config':<6} {'ranks':<14} {'chor fr/s':>10} {'torch fr/s':>11} {'ratio':>6} {'vs N=1':>7} {'MB/step':>8} {'wait ms':>8} {'sum ms':>7}")
for r in chor:
    c, n = r["config"], r["ranks"]
    ref = next((p for p in peer if p["bench_config"] == c and p["ranks"] == n), None)
    one = next(x for x in chor if x["config"] == c and x["ranks"] == 1)
    label = f"{n} x {r.get('threads_per_rank', 2)} thr" + ("" if r.get("overlap", True) else ", after")
    mb = f"{r['bytes_per_step'] / 1e6:.1f}" if "bytes_per_step" in r else "-"
    wait = f"{r['exchange_wait_ms']:.1f}" if "exchange_wait_ms" in r else "-"
    alone = f"{r['allreduce_ms']:.1f}" if "allreduce_ms" in r else "-"
    torch = f"{ref['frames_per_s']:.0f}" if ref and r.get("overlap", True) else "-"
    ratio = f"{r['frames_per_s'] / ref['frames_per_s']:.2f}" if ref and r.get("overlap", True) else "-"
    print(f"{c:<6} {label:<14} {r['frames_per_s']:>10.0f} {torch:>11} {ratio:>6} {r['frames_per_s'] / one['frames_per_s']:>7.2f} {mb:>8} {wait:>8} {alone:>7}")
PY
