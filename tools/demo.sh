#!/usr/bin/env bash
# velest's main job on the bundled default (the README's first command runs it
# through `cmake --workflow --preset demo`):
#   1. simulates a sample drive of the reference car (a Formula Student
#      autocross at the limit, with the paper's IMU2 freeze) with velest-sim;
#   2. replays it through `velest replay`: with the default output (fused: the
#      MKF with the bundled RNN-1's vx and vy entering it with their predicted
#      variance; nn/models/rnn1.vnn), then with the MKF alone and with the
#      network alone (--output mkf, --output gru);
#   3. evaluates the three, and the reference MKF that has the velocity
#      sensors, against ground truth in the paper's Table III layout, with the
#      calibration of each one's standard deviations, and draws the paper's
#      figures and the reliability diagram.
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

echo "demo: 2/3 velest replay: the default output (fused, RNN-1 $model in the MKF), the MKF alone, the GRU alone"
extra=()
if [ -f "$model" ]; then
  "$build/app/velest" replay "$drive.log" --t0 "$t0" --weights "$model" --out "$drive.velest_fused.csv" \
    --frames "$drive.velest_frames.log"
  extra+=(--estimator velest_fused=velest_fused)
else
  echo "demo: $model is missing: the table shows the MKF only"
fi
"$build/app/velest" replay "$drive.log" --t0 "$t0" --output mkf --weights "" --out "$drive.velest_mkf.csv" --quiet
extra+=(--estimator velest_mkf=velest_mkf)
if [ -f "$model" ]; then
  "$build/app/velest" replay "$drive.log" --t0 "$t0" --weights "$model" --output gru --out "$drive.velest_rnn1.csv" \
    --quiet
  extra+=(--estimator velest_rnn1=velest_rnn1)
fi

echo "demo: 3/3 evaluation against ground truth (first 1 s of the drive excluded)"
"$py" tools/eval/velest_eval.py all "$drive.log" --out "$out" --runner "$build/tools/eval/velest-eval-run" \
  "${extra[@]}" >/dev/null
echo
sed -n '/## against ground truth/,/^## against the reference/p' "$out/table.md" | sed '$d'
sed -n '/## Calibration/,/^## MKF consistency/p' "$out/table.md" | sed '$d'
echo "demo: baseline = velest's MKF (single-track model), paper = the paper's baseline MKF, reference = the paper's"
echo "      MKF with the optical and GNSS velocity sensors (tools/eval);"
echo "      velest_fused = what velest sends on CAN by default; velest_mkf/velest_rnn1 = with --output mkf / gru."
echo "demo: full table: $out/table.md; plots: $out/plots/; velest's output frames: $drive.velest_frames.log"
