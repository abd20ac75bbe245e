#!/usr/bin/env bash
# Training targets from the reference pipeline over a team's own velocity
# sensors: the sample drive exported as a team CSV (100 Hz) whose reference
# is an optical and a GNSS velocity sensor (no reference states), imported,
# run through the reference MKF and smoothing (velest_eval.py run + targets),
# and split with target = "pipeline". The targets in the test split's feature
# file must be close to the simulator's ground truth.
#   pipeline_targets.sh <build-dir> <work-dir>
set -euo pipefail
build=$(cd "$1" && pwd)
work=$2
src=$(cd "$(dirname "$0")/../.." && pwd)
py=/usr/bin/python3
sample=$src/test/data/sim/sample
rm -rf "$work"
mkdir -p "$work/drives"
cd "$work"
cat > team.toml <<'TOML'
[csv]
time_column = "t_ms"
time_unit = "ms"
t0_unix_s = 1780308000.0
max_gap_s = 0.05

[signals]
imu1_ax        = { column = "ax1", unit = "m/s^2" }
imu1_ay        = { column = "ay1", unit = "m/s^2" }
imu1_yaw_rate  = { column = "r1",  unit = "rad/s" }
imu2_ax        = { column = "ax2", unit = "m/s^2" }
imu2_ay        = { column = "ay2", unit = "m/s^2" }
imu2_yaw_rate  = { column = "r2",  unit = "rad/s" }
wheel_speed_fl = { column = "wfl", unit = "rad/s" }
wheel_speed_fr = { column = "wfr", unit = "rad/s" }
wheel_speed_rl = { column = "wrl", unit = "rad/s" }
wheel_speed_rr = { column = "wrr", unit = "rad/s" }
steering_angle = { column = "delta", unit = "rad" }

[reference_sensors]
optical_vx = { column = "opt_vx", unit = "km/h" }
optical_vy = { column = "opt_vy", unit = "km/h" }
gnss_vx    = { column = "gnss_vx", unit = "m/s" }
gnss_vy    = { column = "gnss_vy", unit = "m/s" }
TOML
"$build/tools/import/velest-import" export --mapping team.toml --log "$sample.log" --truth "$sample.truth.csv" \
  --out team.csv --rate-hz 100
# one drive twice: a test drive, and one cut into training and validation ranges
for d in test_drive train_drive; do
  "$build/tools/import/velest-import" csv --mapping team.toml --out "drives/$d" team.csv
done
"$py" "$src/tools/eval/velest_eval.py" run --dataset drives --split all --out drives/eval \
  --runner "$build/tools/eval/velest-eval-run" >/dev/null
"$py" "$src/tools/eval/velest_eval.py" targets --dataset drives --split all --out drives/eval >/dev/null
cat > dataset.toml <<'TOML'
rate_hz = 200
target = "pipeline"
targets_dir = "eval"
[splits]
train = ["train_drive@0-15"]
validation = ["train_drive@15-"]
test = ["test_drive"]
TOML
"$py" "$src/tools/import/splits.py" dataset.toml --drives drives --out features \
  --features-tool "$build/tools/features/velest-features"
# each split config has its own manifest beside the drives (two configs may share the folder)
cmp -s drives/manifest.dataset.csv drives/manifest.csv ||
  { echo "pipeline_targets: FAIL: splits.py wrote no drives/manifest.dataset.csv"; exit 1; }
"$py" - "$src" "$sample.truth.csv" features/test_test_drive.vfeat <<'PY'
import sys
import numpy as np
sys.path[:0] = [sys.argv[1] + "/tools/train", sys.argv[1] + "/tools/eval"]
import velest_eval as ve
import velest_formats as vf
t = vf.read_feature_file(sys.argv[3])
truth, comments = ve.read_table(sys.argv[2])
t0 = float(next(c.split(":", 1)[1] for c in comments if c.startswith("t0_unix_s")))
tt = t0 + truth["t_s"]
tf = t.t0_s + np.arange(len(t.data)) / t.sample_rate_hz
ok = True
for o, limit in (("vx", 0.08), ("vy", 0.04)):
    col = t.columns.index("target." + o)
    m = np.isfinite(t.data[:, col]) & (tf > tt[0] + 1.0) & (tf < tt[-1])
    e = t.data[m, col] - np.interp(tf[m], tt, truth[o + "_m_s"])
    rmse = float(np.sqrt(np.mean(e ** 2)))
    print("pipeline_targets: target.%s vs ground truth: RMSE %.4f m/s over %d rows (%.0f%% of the drive; limit %.2f)"
          % (o, rmse, m.sum(), 100.0 * m.mean(), limit))
    ok &= m.mean() > 0.9 and rmse < limit
sys.exit(0 if ok else "pipeline_targets: FAIL")
PY
