#!/usr/bin/env bash
# chor's speed beside the PyTorch reference, measured here in the same run,
# reported as ratios. Needs build/chor and the reference's packages
# (../shared/bench/peer.sh --install, once, as root).
#   scripts/bench.sh [S|M|P|all]
# Like peer.sh, it unsets OPENBLAS_CORETYPE/OPENBLAS_L2_SIZE for its commands
# only (OpenBLAS then uses its AVX-512 kernels); tests and CI keep them.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/bench-configs.sh
which=${1:-all}
peer=${CHOR_PEER:-../shared/bench/peer.sh}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
chor() { env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE ./build/chor "$@"; }

chor bench --config "$which" --json | tee "$out/chor.jsonl"
# The bfloat16 options, mixed-precision training and generation, beside the same float32 reference
# (skipped, and said so, where the CPU has no AVX512_BF16).
if chor bench --mode gemm --json | grep -q '"gemm-bf16"'; then
  chor bench --config "$which" --mode train --bf16 --json | tee -a "$out/chor.jsonl"
  chor bench --config "$which" --mode generate --bf16 --json | tee -a "$out/chor.jsonl"
else
  echo "bench.sh: this CPU has no AVX512_BF16: the --bf16 rows are not measured" >&2
fi
configs=$([ "$which" = all ] && echo "S M P" || echo "$which")
for c in $configs; do
  args=$(reference_args "$c")
  for cell in fused peephole; do
    "$peer" --cell $cell --mode train $args --tag "$c" | sed "s/^{/{\"bench_config\": \"$c\", /" | tee -a "$out/peer.jsonl"
  done
  for b in 1 16; do
    "$peer" --cell fused --mode generate ${args/--batch [0-9]*/} --batch $b --tag "$c" \
      | sed "s/^{/{\"bench_config\": \"$c\", \"streams\": $b, /" | tee -a "$out/peer.jsonl"
  done
done
/usr/bin/python3 - "$out/chor.jsonl" "$out/peer.jsonl" <<'PY'
import json, sys
chor = [json.loads(l) for l in open(sys.argv[1])]
peer = [json.loads(l) for l in open(sys.argv[2])]
print(f"\n{'config':<6} {'mode':<16} {'chor fr/s':>10} {'torch fr/s':>11} {'ratio':>6}")
peak = next((r["gflops"] for r in chor if r["mode"] == "gemm"), None)
peak_bf16 = next((r["gflops"] for r in chor if r["mode"] == "gemm-bf16"), None)
if peak_bf16:
    print(f"GEMM peaks (2048^3): float32 {peak:.0f} GFLOP/s, bfloat16 {peak_bf16:.0f} GFLOP/s ({peak_bf16 / peak:.2f}x)")
f32_train = {r["config"]: r for r in chor if r["mode"] == "train"}
for r in chor:
    if r["mode"].startswith("gemm"):
        continue
    c, mode = r["config"], r["mode"]
    label = mode + (" bf16" if r.get("precision") == "bf16" else "")
    if mode.startswith("train"):
        ref = [p for p in peer if p.get("bench_config") == c and p.get("mode", "train") == "train"]
        best = max(ref, key=lambda p: p["frames_per_s"], default=None)  # the reference's faster cell
    else:
        streams = 1 if mode == "generate" else 16
        best = next((p for p in peer if p.get("bench_config") == c and p.get("streams") == streams), None)
    extra = ""
    if mode == "train" and peak:
        extra = f"  {r['gflops']:.0f} GFLOP/s = {100 * r['gflops'] / peak:.0f} % of the {peak:.0f} GFLOP/s GEMM peak"
    elif mode == "train-bf16" and peak and peak_bf16:
        f32 = f32_train.get(c)
        extra = (f"  {r['gflops']:.0f} GFLOP/s = {100 * r['gflops'] / peak:.0f} % of the float32 peak, "
                 f"{100 * r['gflops'] / peak_bf16:.0f} % of the bfloat16 peak"
                 + (f"; {r['frames_per_s'] / f32['frames_per_s']:.2f}x chor's float32 training" if f32 else ""))
    elif "of_read_bound" in r:
        extra = f"  {100 * r['of_read_bound']:.0f} % of the weight-read bound ({r['read_bound_frames_per_s']:.0f} fr/s)"
    if best:
        print(f"{c:<6} {label:<16} {r['frames_per_s']:>10.0f} {best['frames_per_s']:>11.0f} {r['frames_per_s'] / best['frames_per_s']:>6.2f}{extra}")
PY
