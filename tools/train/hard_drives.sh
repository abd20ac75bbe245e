#!/usr/bin/env bash
# Training drives of the conditions the standard plan has least of (tools/reproduce.sh step 1b): hot cars,
# aggression 1.2-1.3 and wet at the limit, each car randomised (`--vary`), half of the autocross drives on
# Formula Student rules layouts, a quarter of the drives with a sensor fault. COUNT drives of 90 s (default
# 60, 1 h 30 min), plain drive and track seeds 8201, 8202, ...: outside the reserved held-out and benchmark
# seeds (velest-sim refuses those) and apart from the variance heads' calibration drives (8001-8024). Each
# block of 60 drives has the same mix of conditions; from the second block on, its temperatures and
# aggressions are the first block's shifted along the same grid (the first 60 drives do not depend on COUNT).
# Each drive gets its reference target (the reference-mode MKF, smoothed) and a feature file, as the
# dataset's drives.
#   tools/train/hard_drives.sh [build-dir] [out-dir] [count]   -> out-dir/features/h<seed>.vfeat
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build/release}
out=${2:-build/hard}
count=${3:-60}
[[ "$count" =~ ^[1-9][0-9]*$ ]] && [ "$count" -le 800 ] || { echo "hard_drives: count must be 1-800 (seeds 8201-9000)" >&2; exit 2; }
py=/usr/bin/python3
sim="$build/tools/sim/velest-sim"
mkdir -p "$out/drives" "$out/eval" "$out/features"
surfaces=(flat gravel bumpy wet)
faults=("dropout:inverter_rl@30-35" "freeze:imu2@40" "dropout:steering@50-52" "dropout:inverter_fr@20-21.5")
logs=()
for i in $(seq 0 $((count - 1))); do
  s=$((8201 + i))
  k=$(((i % 20 + 7 * (i / 60)) % 20))  # block 0: i % 20
  case $(((i % 60) / 20)) in
    0) surface=${surfaces[$((i % 4))]}  # hot: ambient 50-60 C
       temp=$((50 + (k * 7) % 11)); aggression=$(awk -v k="$k" 'BEGIN { printf "%.2f", 1.0 + 0.2 * (k % 5) / 4 }') ;;
    1) surface=${surfaces[$((i % 4))]}  # high aggression: 1.2-1.3
       temp=$((15 + (k * 13) % 41)); aggression=$(awk -v k="$k" 'BEGIN { printf "%.2f", 1.2 + 0.1 * (k % 5) / 4 }') ;;
    *) surface=wet                      # wet at the limit: 1.1-1.25
       temp=$((10 + (k * 11) % 31)); aggression=$(awk -v k="$k" 'BEGIN { printf "%.2f", 1.1 + 0.15 * (k % 4) / 3 }') ;;
  esac
  args=(--surface "$surface" --aggression "$aggression" --temp "$temp" --seed "$s" --vary "$s" --duration 90
        --track autocross --track-seed "$s" --length $((300 + (i * 53) % 400)) --fault frame_loss:all@0-end:0.0005)
  if [ $((i % 2)) = 1 ]; then args+=(--layout fs-rules); fi
  if [ $((i % 4)) = 3 ]; then args+=(--fault "${faults[$(((i / 4) % 4))]}"); fi
  "$sim" drive --out "$out/drives/h$s" "${args[@]}" >/dev/null
  logs+=("$out/drives/h$s.log")
done
"$py" tools/eval/velest_eval.py run "${logs[@]}" --out "$out/eval" --runner "$build/tools/eval/velest-eval-run" >/dev/null
"$py" tools/eval/velest_eval.py targets "${logs[@]}" --out "$out/eval" >/dev/null
for log in "${logs[@]}"; do
  d=$(basename "$log" .log)
  "$build/tools/features/velest-features" --log "$log" --truth "$out/drives/$d.truth.csv" \
    --target "$out/eval/$d.target.csv" --out "$out/features/$d.vfeat" 2>/dev/null
done
rm -f "$out"/drives/*.log "$out"/eval/*.csv  # only the feature files are needed from here on
echo "hard drives: ${#logs[@]} in $out/features"
