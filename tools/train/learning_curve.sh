#!/usr/bin/env bash
# RNN-1's learning curve and recipe comparisons on the drives tools/reproduce.sh generated: each run trains
# RNN-1 with the committed recipe (or one change to it) on a nested amount of training data, one core each,
# one after another, then replays the standard test split and the held-out benchmark through
# `velest replay --output gru` and prints the RMSE against ground truth.
#
#   tools/train/learning_curve.sh [build-dir] [reproduce-dir] [out-dir] [epochs] [runs...]
#     runs: NAME:SEEDS[:train.py options], SEEDS the extra dataset seeds of reproduce-dir/more/ (comma-separated,
#     "-" for none) on top of the standard training split, e.g. "22min:-" "1h:2" "1h_leaky:2:--activation leaky_relu"
#   -> out-dir/<run>/model.vnn, out-dir/<run>.train.log, out-dir/learning_curve.md
#
# The default runs: the paper's 22 min (the standard training split), the same with mirror images and 64 epochs
# (a run's options come after [epochs] and win), + seed 2 (55 min), + seeds 2-3 (1.45 h), and at 55 min
# leaky-ReLU instead of tanh and the paper's 7.5 % output dropout instead of none. The full data is
# tools/reproduce.sh's own model (nn/models/rnn1.vnn). On the 2-core development machine: about 45 min.
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build/release}
repro=${2:-build/reproduce}
out=${3:-build/learning_curve}
epochs=${4:-16}
shift $(($# < 4 ? $# : 4))
runs=("$@")
if [ ${#runs[@]} = 0 ]; then
  runs=("22min:-" "22min_mirror_64epochs:-:--augment-mirror 0.5 --epochs 64 --patience 64" "55min:2" "1.45h:2,3"
        "55min_leaky_relu:2:--activation leaky_relu" "55min_dropout7.5:2:--dropout 0.075")
fi
py=/usr/bin/python3
export OPENBLAS_NUM_THREADS=1
[ -d "$repro/features" ] || { echo "learning_curve: no $repro/features (run tools/reproduce.sh first)" >&2; exit 1; }
mkdir -p "$out"
# the committed recipe (tools/reproduce.sh step 4); a run's options come after it and override it
. tools/train/recipe.sh
recipe=(--arch rnn1 "${recipe[@]}")
bench="$out/benchmark"
if [ ! -f "$bench/drives/manifest.csv" ]; then
  "$build/tools/sim/velest-sim" benchmark --out "$bench/drives" >/dev/null
fi
rows=()
for run in "${runs[@]}"; do
  IFS=: read -r name seeds options <<<"$run"
  data=(--data "$repro/features/train_*.vfeat")
  hours=$(awk -F, '$2 == "train" { s += $5 } END { printf "%.4f", s / 3600 }' "$repro/dataset/manifest.csv")
  if [ "$seeds" != "-" ]; then
    for s in ${seeds//,/ }; do
      data+=(--data "$repro/more/seed$s/features/*.vfeat")
      hours=$(awk -F, -v h="$hours" '!/^#/ && NR > 1 { s += $5 } END { printf "%.4f", h + s / 3600 }' \
        "$repro/more/seed$s/dataset/manifest.csv")
    done
  fi
  echo "learning_curve: $name: $hours h of drives, training (log: $out/$name.train.log)"
  t0=$(date +%s)
  # shellcheck disable=SC2086  # the run's options are words
  "$py" tools/train/train.py "${data[@]}" --val "$repro/features/validation_*.vfeat" "${recipe[@]}" \
    --epochs "$epochs" $options --out "$out/$name" --quiet >"$out/$name.train.log" 2>&1
  minutes=$(awk -v s="$(( $(date +%s) - t0 ))" 'BEGIN { printf "%.1f", s / 60 }')
  ev="$out/$name.eval"
  mkdir -p "$ev"
  for log in "$repro"/dataset/test_*.log "$bench"/drives/*.log; do
    d=$(basename "$log" .log)
    t=$(sed -n 's/^# t0_unix_s: *//p' "${log%.log}.truth.csv")
    "$build/app/velest" replay "$log" --t0 "$t" --weights "$out/$name/model.vnn" --output gru --quiet \
      --out "$ev/$d.gru.csv"
  done
  "$py" tools/eval/velest_eval.py table --dataset "$repro/dataset" --split test --out "$ev" --estimator gru=gru \
    >/dev/null
  "$py" tools/eval/velest_eval.py benchmark --dataset "$bench/drives" --out "$ev" --estimator network=gru >/dev/null
  test=$(awk -F, '$1 == "truth" && $2 == "gru" && ($3 == "vx" || $3 == "vy") { printf "%s%.3f", n++ ? " / " : "", $5 }' \
    "$ev/table.csv")
  groups=$(awk -F, 'NR > 1 && $2 == "network" { printf "%s%.3f", n++ ? " | " : "", $5 }' "$ev/benchmark.csv")
  [ -n "${header:-}" ] || header=$(awk -F, 'NR > 1 && $2 == "network" { printf "%s%s", n++ ? " | " : "", $1 }' \
    "$ev/benchmark.csv")
  rows+=("| $name | $hours | ${options:--} | $minutes | $test | $groups |")
  echo "learning_curve: $name: test vx / vy $test; benchmark vy per group $groups ($minutes min)"
done
{
  echo "RNN-1 float, velest replay --output gru, RMSE against ground truth (m/s); benchmark: vy per group"
  echo
  echo "| run | drive hours | options | training min | test vx / vy | $header |"
  echo "|---|---|---|---|---|$(printf '%s' "$header" | awk -F'|' '{ for (i = 1; i <= NF; ++i) printf "---|" }')"
  printf '%s\n' "${rows[@]}"
  echo "| vy = 0 | | | | | $(awk -F, 'NR > 1 && $2 == "network" { printf "%s%.3f", n++ ? " | " : "", $9 }' \
    "$ev/benchmark.csv") |"
} >"$out/learning_curve.md"
cat "$out/learning_curve.md"
