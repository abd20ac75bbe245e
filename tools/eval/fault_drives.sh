#!/usr/bin/env bash
# The fault drives of the fused output's figures (tools/eval/README.md): 3 new-seed autocross drives
# (seeds 9301-9303, track seeds 9401-9403; no training, tuning or held-out drive uses them), each clean,
# with one inverter (rear left) silent 40-45 s, and with all four inverters silent 40-45 s.
#   tools/eval/fault_drives.sh [build-dir] [out-dir]
#   tools/eval/fusion_eval.sh OUT -- OUT_DIR/*.log && tools/eval/fault_check.py OUT OUT_DIR/*.log
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build/release}
out=${2:-build/faults}
sim="$build/tools/sim/velest-sim"
mkdir -p "$out"
i=0
for surf in flat gravel bumpy; do
  seed=$((9301 + i))
  i=$((i + 1))
  common=(--track autocross --track-seed $((seed + 100)) --surface "$surf" --duration 90 --aggression 1.1 --seed "$seed"
          --fault frame_loss:all@0-end:0.0005)
  "$sim" drive --out "$out/f${seed}_clean" "${common[@]}" >/dev/null
  "$sim" drive --out "$out/f${seed}_inv1" "${common[@]}" --fault dropout:inverter_rl@40-45 >/dev/null
  "$sim" drive --out "$out/f${seed}_inv4" "${common[@]}" --fault dropout:inverter_fl@40-45 \
    --fault dropout:inverter_fr@40-45 --fault dropout:inverter_rl@40-45 --fault dropout:inverter_rr@40-45 >/dev/null
done
echo "fault drives: $((3 * i)) in $out"
