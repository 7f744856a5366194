#!/usr/bin/env bash
# Issue 35's equivalence check: the shipped recipe (scripts/ship-model.sh default: 6,000 steps, then
# 1,000 auto-conditioned from the best weights) trained twice, in float32 and with --bf16, and the
# held-out NLL of both at every validation, side by side, with the largest relative difference and
# each run's training time. Needs an AVX512_BF16 CPU (chor train --bf16 refuses elsewhere). The
# environment as ship-model.sh runs (OPENBLAS variables kept), so the float32 run is the shipped one.
#   scripts/bf16-equivalence.sh [BASE_STEPS [AC_STEPS]]      (6000 1000)
# Writes out/bf16/{f32,bf16}-{base,run} and out/bf16/equivalence.json.
set -euo pipefail
cd "$(dirname "$0")/.."
data=${CHOR_DATA:-../shared/data}
out=${CHOR_OUT:-out}
base_steps=${1:-6000}
ac_steps=${2:-1000}
export OMP_NUM_THREADS=2
[ -f "$out/corpus/corpus.json" ] || ./build/chor import "$data/cmu-dance/salsa" "$data/cmu-dance/indian" \
  "$data/cmu-dance/martial" --fps-in salsa=60 --fps 30 --skeleton kinect25 --val-fraction 0.1 -o "$out/corpus" \
  --force --quiet
model=(--layers 3 --hidden 256 --mixtures 8 --seq 64 --batch 16 --seed 1 --checkpoint-every 500 --preset chor
  --target absolute --coords grounded --augment none)
mkdir -p "$out/bf16"
rm -f "$out/bf16/seconds.txt"
for precision in f32 bf16; do
  flag=(); [ $precision = bf16 ] && flag=(--bf16)
  start=$SECONDS
  ./build/chor train "$out/corpus" -o "$out/bf16/$precision-base" \
    --force --quiet "${model[@]}" "${flag[@]}" --steps "$base_steps" --val-every 500
  ./build/chor train "$out/corpus" -o "$out/bf16/$precision-run" \
    --force --quiet "${model[@]}" "${flag[@]}" --steps "$ac_steps" --val-every 250 \
    --init "$out/bf16/$precision-base" --auto-condition 4 --lr 3e-4
  echo "$precision $((SECONDS - start))" >> "$out/bf16/seconds.txt"
done
/usr/bin/python3 - "$out/bf16" <<'PY'
import json, pathlib, sys
root = pathlib.Path(sys.argv[1])
def vals(run):
    return [(j["step"], j["val_nll"]) for j in map(json.loads, open(root / run / "log.jsonl")) if "val_nll" in j]
seconds = dict(line.split() for line in open(root / "seconds.txt").read().split("\n") if line)
report = {"seconds": {k: float(v) for k, v in seconds.items()}}
worst = 0
for phase in ("base", "run"):
    f32, b16 = vals(f"f32-{phase}"), vals(f"bf16-{phase}")
    print(f"{phase}: step, validation NLL float32, bf16, difference")
    rows = []
    for (s, a), (s2, b) in zip(f32, b16):
        assert s == s2, (s, s2)
        d = abs(b - a) / abs(a)
        worst = max(worst, d)
        rows.append({"step": s, "f32": a, "bf16": b, "relative": d})
        print(f"  {s:>5} {a:9.2f} {b:9.2f} {100 * d:6.2f} %")
    report[phase] = rows
report["largest_relative"] = worst
print(f"largest difference {100 * worst:.2f} %; training time float32 {report['seconds']['f32']:.0f} s, "
      f"bf16 {report['seconds']['bf16']:.0f} s")
(root / "equivalence.json").write_text(json.dumps(report, indent=1))
PY
