#!/usr/bin/env bash
# velest's main job on the bundled default (the README's first command runs it
# through `cmake --workflow --preset demo`):
#   1. simulates a sample drive of the reference car (a Formula Student
#      autocross at the limit, with the paper's IMU2 freeze) with velest-sim;
#   2. replays it through `velest replay`, once with the MKF alone (the paper's
#      baseline) and once with the bundled GRU (RNN-1, nn/models/rnn1.vnn);
#   3. evaluates both, and the reference MKF that has the velocity sensors,
#      against ground truth in the paper's Table III layout, and draws the
#      paper's figures.
#   tools/demo.sh [build-dir] [out-dir]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/release}
out=${2:-build/demo}
py=/usr/bin/python3
model=nn/models/rnn1.vnn
mkdir -p "$out"
drive="$out/sample_autocross"

echo "demo: 1/3 simulating a 120 s autocross of the reference car (seed 7, IMU2 freezes at 80 s)"
"$build/tools/sim/velest-sim" drive --out "$drive" --track autocross --track-seed 7 --surface flat --temp 35 \
  --duration 120 --aggression 1.0 --seed 7 --fault freeze:imu2@80 >/dev/null
t0=$(sed -n 's/^# t0_unix_s: *//p' "$drive.truth.csv")

echo "demo: 2/3 velest replay: MKF alone, then the GRU (RNN-1, $model) with the MKF as fallback"
"$build/app/velest" replay "$drive.log" --t0 "$t0" --output mkf --weights "" --out "$drive.velest_mkf.csv" \
  --frames "$drive.velest_frames.log"
if [ -f "$model" ]; then
  "$build/app/velest" replay "$drive.log" --t0 "$t0" --weights "$model" --output gru --out "$drive.velest_rnn1.csv"
  extra=(--estimator velest_rnn1=velest_rnn1)
else
  echo "demo: $model is missing: the table shows the MKF only"
  extra=()
fi

echo "demo: 3/3 evaluation against ground truth (first 1 s of the drive excluded)"
"$py" tools/eval/velest_eval.py all "$drive.log" --out "$out" --runner "$build/tools/eval/velest-eval-run" \
  --estimator velest_mkf=velest_mkf "${extra[@]}" >/dev/null
echo
sed -n '/## against ground truth/,/^## against the reference/p' "$out/table.md" | sed '$d'
echo "demo: baseline = velest's MKF (single-track model), paper = the paper's baseline MKF, reference = the paper's"
echo "      MKF with the optical and GNSS velocity sensors (tools/eval);"
echo "      velest_mkf/velest_rnn1 = what velest sends on CAN with --output mkf / --output gru."
echo "demo: full table: $out/table.md; plots: $out/plots/; velest's output frames: $drive.velest_frames.log"
