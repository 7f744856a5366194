#!/usr/bin/env bash
# Issue 35's equivalence check: the shipped recipe (scripts/ship-model.sh default: 6,000 steps, then
# 1,000 auto-conditioned from the best weights) trained in float32 and with --bf16, once a seed, and
# the held-out NLL of every run at every validation: per seed, bf16 against float32, and over seeds
# the two means and float32's own spread (what a change of seed alone does), with each run's training
# time. Needs an AVX512_BF16 CPU (chor train --bf16 refuses elsewhere). The environment as
# ship-model.sh runs (OPENBLAS variables kept), so seed 1's float32 run is the shipped model.
# With CHOR_QUALITY=1 each run's best checkpoint (what ship-model.sh ships) also goes through
# scripts/quality.sh (about 2 min a run), and the report says which of its targets each one meets.
#   CHOR_SEEDS="1 2 3" CHOR_QUALITY=1 scripts/bf16-equivalence.sh [BASE_STEPS [AC_STEPS]]   (seed 1; 6000 1000)
# Writes out/bf16/seed<N>/{f32,bf16}-{base,run} and quality-{f32,bf16}/ (what is already there for these
# steps is kept, so adding a seed trains only the new one) and out/bf16/equivalence.json.
set -euo pipefail
cd "$(dirname "$0")/.."
data=${CHOR_DATA:-../shared/data}
out=${CHOR_OUT:-out}
seeds=${CHOR_SEEDS:-1}
base_steps=${1:-6000}
ac_steps=${2:-1000}
export OMP_NUM_THREADS=2
[ -f "$out/corpus/corpus.json" ] || ./build/chor import "$data/cmu-dance/salsa" "$data/cmu-dance/indian" \
  "$data/cmu-dance/martial" --fps-in salsa=60 --fps 30 --skeleton kinect25 --val-fraction 0.1 -o "$out/corpus" \
  --force --quiet
model=(--layers 3 --hidden 256 --mixtures 8 --seq 64 --batch 16 --checkpoint-every 500 --preset chor
  --target absolute --coords grounded --augment none)
for seed in $seeds; do
  dir="$out/bf16/seed$seed"
  mkdir -p "$dir"
  for precision in f32 bf16; do
    # A finished run of these steps is kept, so adding a seed trains only the new one.
    if [ -f "$dir/$precision.seconds" ] && [ -f "$dir/$precision-run/metrics.json" ] &&
       [ "$(cat "$dir/$precision.steps" 2>/dev/null)" = "$base_steps $ac_steps" ]; then continue; fi
    flag=(); [ $precision = bf16 ] && flag=(--bf16)
    start=$SECONDS
    ./build/chor train "$out/corpus" -o "$dir/$precision-base" --seed "$seed" \
      --force --quiet "${model[@]}" "${flag[@]}" --steps "$base_steps" --val-every 500
    ./build/chor train "$out/corpus" -o "$dir/$precision-run" --seed "$seed" \
      --force --quiet "${model[@]}" "${flag[@]}" --steps "$ac_steps" --val-every 250 \
      --init "$dir/$precision-base" --auto-condition 4 --lr 3e-4
    echo "$((SECONDS - start))" > "$dir/$precision.seconds"
    echo "$base_steps $ac_steps" > "$dir/$precision.steps"
    rm -rf "$dir/quality-$precision"
  done
  [ "${CHOR_QUALITY:-0}" = 1 ] || continue
  for precision in f32 bf16; do
    [ -f "$dir/quality-$precision/quality.json" ] && continue
    CHOR_QUALITY_MODEL="$dir/$precision-run" CHOR_QUALITY_OUT="$dir/quality-$precision" scripts/quality.sh > /dev/null
  done
done
/usr/bin/python3 - "$out/bf16" $seeds <<'PY'
import json, pathlib, statistics, sys
root, seeds = pathlib.Path(sys.argv[1]), sys.argv[2:]
def vals(seed, run):
    log = root / f"seed{seed}" / run / "log.jsonl"
    return [(j["step"], j["val_nll"]) for j in map(json.loads, open(log)) if "val_nll" in j]
def seconds(seed, precision):
    return float((root / f"seed{seed}" / f"{precision}.seconds").read_text())
def spread(xs):
    return statistics.stdev(xs) if len(xs) > 1 else 0.0
report = {"seeds": [int(s) for s in seeds], "phases": {}}
for phase in ("base", "run"):
    runs = {p: [vals(s, f"{p}-{phase}") for s in seeds] for p in ("f32", "bf16")}
    steps = [s for s, _ in runs["f32"][0]]
    for p in runs:
        for r in runs[p]:
            assert [s for s, _ in r] == steps, f"{phase}: runs validated at different steps"
    rows = []
    print(f"{phase}: step, held-out NLL float32 and bf16 per seed; means, apart; float32's spread over seeds")
    for i, step in enumerate(steps):
        f32 = [r[i][1] for r in runs["f32"]]
        b16 = [r[i][1] for r in runs["bf16"]]
        mf, mb = statistics.mean(f32), statistics.mean(b16)
        row = {"step": step, "f32": f32, "bf16": b16, "f32_mean": mf, "bf16_mean": mb,
               "relative": abs(mb - mf) / abs(mf), "f32_spread": spread(f32), "bf16_spread": spread(b16)}
        rows.append(row)
        pairs = " ".join(f"{a:7.2f}/{b:7.2f}" for a, b in zip(f32, b16))
        print(f"  {step:>5} {pairs}   {mf:7.2f} {mb:7.2f} {100 * row['relative']:5.1f} %   "
              f"sd {row['f32_spread']:.2f}")
    report["phases"][phase] = rows
last = report["phases"]["run"][-1]
# What ship-model.sh ships: each run's best checkpoint (the lowest held-out NLL of its validations).
best = {p: [min(vals(s, f"{p}-run"), key=lambda v: v[1]) for s in seeds] for p in ("f32", "bf16")}
report["best"] = {p: [{"step": s, "val_nll": v} for s, v in best[p]] for p in best}
mean_best = {p: statistics.mean(v for _, v in best[p]) for p in best}
report["best_relative"] = (mean_best["bf16"] - mean_best["f32"]) / abs(mean_best["f32"])
report["last_relative"] = (last["bf16_mean"] - last["f32_mean"]) / abs(last["f32_mean"])
report["seconds"] = {p: [seconds(s, p) for s in seeds] for p in ("f32", "bf16")}
def said(p):
    return ", ".join(f"{v:.2f} (step {s})" for s, v in best[p])
print(f"best checkpoints (what ship-model.sh ships): float32 {said('f32')}, mean {mean_best['f32']:.2f} "
      f"(sd {spread([v for _, v in best['f32']]):.2f}); bf16 {said('bf16')}, mean {mean_best['bf16']:.2f}")
print(f"bf16 against float32 (negative: bf16 lower, better): best {100 * report['best_relative']:+.1f} %, "
      f"step {last['step']} {100 * report['last_relative']:+.1f} % over {len(seeds)} seed(s); training time float32 "
      f"{statistics.mean(report['seconds']['f32']):.0f} s, bf16 {statistics.mean(report['seconds']['bf16']):.0f} s a seed")
# The quality benchmark's targets (scripts/quality.sh) each run meets, where it was run.
report["quality"] = {}
for p in ("f32", "bf16"):
    for s in seeds:
        q = root / f"seed{s}" / f"quality-{p}" / "quality.json"
        if not q.exists():
            continue
        checks = json.loads(q.read_text())["targets"]["checks"]
        missed = [f"{c['label']} ({c['minutes_met']}/{c['minutes']} min)" for c in checks if not c["met"]]
        report["quality"][f"{p} seed {s}"] = {"met": len(checks) - len(missed), "of": len(checks), "missed": missed}
        print(f"quality, {p} seed {s}: {len(checks) - len(missed)} of {len(checks)} targets met"
              + (f"; missed: {', '.join(missed)}" if missed else ""))
(root / "equivalence.json").write_text(json.dumps(report, indent=1))
PY
