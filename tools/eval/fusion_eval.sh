#!/usr/bin/env bash
# The fused output against --output gru and --output mkf on a set of drives, as the car gets them:
# each drive replayed through `velest replay` three times, the baseline and reference MKF run by
# velest-eval-run, then velest_eval's table (RMSE against ground truth, coverage of the standard
# deviations, vy = 0 beside them) and fusion_drives.py's per-drive table.
#   tools/eval/fusion_eval.sh OUT_DIR [--weights W.vnn] [--precision fixed] -- DRIVE.log ...
# (each DRIVE.log next to DRIVE.truth.csv, as velest-sim writes them)
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${VELEST_BUILD:-build/release}
out=$1; shift
replay_opts=()
while [ $# -gt 0 ] && [ "$1" != "--" ]; do replay_opts+=("$1"); shift; done
[ "${1:-}" = "--" ] && shift
mkdir -p "$out"
for log in "$@"; do
  d=$(basename "$log" .log)
  t0=$(sed -n 's/^# t0_unix_s: *//p' "${log%.log}.truth.csv")
  for mode in fused gru mkf; do
    "$build/app/velest" replay "$log" --t0 "$t0" ${replay_opts[@]+"${replay_opts[@]}"} --output "$mode" --quiet \
      --out "$out/$d.$mode.csv"
  done
done
/usr/bin/python3 tools/eval/velest_eval.py run "$@" --out "$out" --runner "$build/tools/eval/velest-eval-run" >/dev/null
/usr/bin/python3 tools/eval/velest_eval.py baselines "$@" --out "$out" \
  --features-tool "$build/tools/features/velest-features" >/dev/null
/usr/bin/python3 tools/eval/velest_eval.py table "$@" --out "$out" --estimator fused=fused --estimator gru=gru \
  --estimator mkf=mkf >/dev/null
/usr/bin/python3 tools/eval/velest_eval.py plots "$@" --out "$out" --estimator fused=fused --estimator gru=gru \
  --estimator mkf=mkf >/dev/null 2>&1 || true
/usr/bin/python3 tools/eval/fusion_drives.py "$out" "$@" | tee "$out/drives.md"
