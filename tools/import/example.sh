#!/usr/bin/env bash
# The worked example of tools/import/README.md: a team's own logs, in its own
# layout, imported into velest's dataset format, trained on, evaluated beside
# non-learned baselines, and deployed in `velest replay`.
#   tools/import/example.sh [build-dir] [out-dir] [epochs]
# 1. ten simulated drives (10 min 24 s of driving) stand in for the team's car (velest-sim drive);
# 2. `velest-import export` plays the team's logger: one ';'-separated CSV per
#    drive at 100 Hz, its own column names and units (ms, g, deg/s, km/h, deg),
#    one IMU, no torques, a reference sensor giving vx and vy (tools/import/example/team-logger.toml);
# 3. `velest-import csv` imports them with that mapping (candump log in velest's DBC, reference on a 100 Hz grid);
# 4. tools/import/splits.py: feature files per split at 100 Hz (tools/import/example/dataset.toml);
# 5. tools/train/train.py: RNN-1 on 8 inputs (IMU1, 4 wheel speeds, steering) -> vx, vy, the paper's
#    windows in seconds (2.5 s windows, 1 s warm-up at 100 Hz), at most [epochs] epochs;
# 6. `velest replay` with the model on the test drive (the GRU steps every 2nd cycle of the 200 Hz loop;
#    yaw rate, ax, ay come from the MKF, source = FUSED);
# 7. tools/eval/velest_eval.py: baseline MKF, kinematic and vy = 0 baselines, the table.
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build/release}
out=${2:-build/import-example}
epochs=${3:-300}
py=/usr/bin/python3
ex=tools/import/example
export OPENBLAS_NUM_THREADS=1 MALLOC_MMAP_THRESHOLD_=4294967296 MALLOC_TRIM_THRESHOLD_=4294967296
start=$(date +%s)
step() { echo "example: $1 ($(($(date +%s) - start)) s)"; }
rm -rf "$out"/{sim,team,drives,features,eval,model}  # only what this script writes
mkdir -p "$out"/{sim,team,drives,features,eval}

step "1/7 simulated drives"
sim="$build/tools/sim/velest-sim"
"$sim" drive --out "$out/sim/ex_autox_flat" --track autocross --track-seed 11 --surface flat --duration 90 --aggression 1.1 --seed 101 >/dev/null
"$sim" drive --out "$out/sim/ex_autox_gravel" --track autocross --track-seed 12 --surface gravel --duration 90 --seed 102 >/dev/null
"$sim" drive --out "$out/sim/ex_autox_wet" --track autocross --track-seed 13 --surface wet --duration 60 --seed 103 >/dev/null
"$sim" drive --out "$out/sim/ex_skidpad" --track skidpad --surface flat --duration 60 --seed 104 >/dev/null
"$sim" drive --out "$out/sim/ex_accel" --track acceleration --surface flat --seed 105 >/dev/null
"$sim" drive --out "$out/sim/ex_autox_flat2" --track autocross --track-seed 16 --surface flat --duration 90 --seed 108 >/dev/null
"$sim" drive --out "$out/sim/ex_autox_gravel2" --track autocross --track-seed 17 --surface gravel --duration 60 --aggression 1.15 --seed 109 >/dev/null
"$sim" drive --out "$out/sim/ex_skidpad_wet" --track skidpad --surface wet --duration 60 --seed 110 >/dev/null
"$sim" drive --out "$out/sim/ex_autox_bumpy" --track autocross --track-seed 14 --surface bumpy --duration 70 --aggression 1.1 --seed 106 >/dev/null
"$sim" drive --out "$out/sim/ex_autox_test" --track autocross --track-seed 15 --surface flat --duration 90 --aggression 1.15 --seed 107 >/dev/null

step "2/7 the team logger's CSV files (100 Hz, team-logger.toml's layout)"
for log in "$out"/sim/*.log; do
  d=$(basename "$log" .log)
  "$build/tools/import/velest-import" export --mapping "$ex/team-logger.toml" --log "$log" \
    --truth "$out/sim/$d.truth.csv" --rate-hz 100 --out "$out/team/$d.csv" 2>/dev/null
done
head -n 3 "$out/team/ex_autox_test.csv"

step "3/7 import"
for csv in "$out"/team/*.csv; do
  d=$(basename "$csv" .csv)
  "$build/tools/import/velest-import" csv --mapping "$ex/team-logger.toml" --rate-hz 100 --out "$out/drives/$d" "$csv"
done

step "4/7 feature files per split"
"$py" tools/import/splits.py "$ex/dataset.toml" --drives "$out/drives" --out "$out/features" \
  --features-tool "$build/tools/features/velest-features"

step "5/7 training (at most $epochs epochs)"
nice -n 10 "$py" tools/train/train.py --data "$out/features/train_*.vfeat" --val "$out/features/validation_*.vfeat" \
  --features imu1_ax,imu1_ay,imu1_yaw_rate,wheel_speed_fl,wheel_speed_fr,wheel_speed_rl,wheel_speed_rr,steering_angle \
  --outputs vx,vy --target truth --arch rnn1 --window 250 --warmup 100 --stride 50 \
  --epochs "$epochs" --patience 25 --seed 1 --out "$out/model" --quiet | tail -n 4
"$build/tools/train/velest-nn" info "$out/model/model.vnn"

step "6/7 velest replay with the model"
for log in "$out"/drives/*.log; do
  d=$(basename "$log" .log)
  grep -q "^$d,test" "$out/drives/manifest.csv" || continue
  t0=$(sed -n 's/^# t0_unix_s: *//p' "$out/drives/$d.truth.csv")
  "$build/app/velest" replay "$log" --t0 "$t0" --weights "$out/model/model.vnn" --output gru --quiet \
    --out "$out/eval/$d.team_rnn.csv"
done

step "7/7 evaluation"
"$py" tools/eval/velest_eval.py run --dataset "$out/drives" --split test --out "$out/eval" \
  --runner "$build/tools/eval/velest-eval-run" >/dev/null
"$py" tools/eval/velest_eval.py baselines --dataset "$out/drives" --split test --out "$out/eval" \
  --features-tool "$build/tools/features/velest-features" >/dev/null
"$py" tools/eval/velest_eval.py table --dataset "$out/drives" --split test --out "$out/eval" \
  --estimator team_rnn=team_rnn >/dev/null
"$py" tools/eval/velest_eval.py plots --dataset "$out/drives" --split test --out "$out/eval" \
  --estimator team_rnn=team_rnn >/dev/null
sed -n '/^## against/,/^## MKF/p' "$out/eval/table.md" | sed '$d'
step "done: table in $out/eval/table.md, plots in $out/eval/plots, model $out/model/model.vnn"
grep -q '^| vy (m/s) |' "$out/eval/table.md" || { echo "example: no vy row in $out/eval/table.md" >&2; exit 1; }
