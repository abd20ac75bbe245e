#!/usr/bin/env bash
# velest's held-out benchmark, scored per group: `velest-sim benchmark` writes the drives (seeds reserved in
# tools/sim/include/velest/sim/reserved_seeds.hpp), each is replayed through `velest replay` with the network
# alone (--output gru), the MKF alone (--output mkf) and the default fused output, and
# `velest_eval.py benchmark` gives each group's RMSE against ground truth beside vy = 0.
#
#   tools/eval/benchmark.sh [build-dir] [out-dir] [velest replay options, e.g. --weights nn/models/rnn2.vnn]
#     -> out-dir/drives/ (the benchmark), out-dir/<drive>.{gru,mkf,fused}.csv, out-dir/benchmark.{md,csv}
#
# About 1 min on the 2-core development machine (18 drives of 60 s).
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build/release}
out=${2:-build/benchmark}
shift $(($# < 2 ? $# : 2))
drives="$out/drives"
if [ ! -f "$drives/manifest.csv" ]; then
  "$build/tools/sim/velest-sim" benchmark --out "$drives" >/dev/null
fi
for log in "$drives"/*.log; do
  d=$(basename "$log" .log)
  t0=$(sed -n 's/^# t0_unix_s: *//p' "${log%.log}.truth.csv")
  for mode in gru mkf fused; do
    "$build/app/velest" replay "$log" --t0 "$t0" "$@" --output "$mode" --quiet --out "$out/$d.$mode.csv"
  done
done
/usr/bin/python3 tools/eval/velest_eval.py benchmark --dataset "$drives" --out "$out" \
  --estimator network=gru --estimator mkf=mkf --estimator fused=fused
