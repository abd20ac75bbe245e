#!/usr/bin/env bash
# The bench test of the README, on a real kernel CAN stack (label vcan: run
# inside user-mode-linux by the socketcan_uml test, or on any Linux with vcan0
# as root): canplayer plays a simulated drive into vcan0, `velest run --can
# vcan0` estimates from it and transmits, candump captures the bus, and the
# captured estimates must match `velest replay` (test/app/compare_estimates.py):
#   - of the sensor frames as velest received them (kernel stamps, same grid):
#     the same estimates, to the frame's resolution;
#   - of the drive's own log: within the effect of timing (frames arrive when
#     canplayer sends them, not on the log's time stamps), which the first
#     comparison measures.
#   vcan_bench.sh <velest> <drive.log> <work-dir>
set -euo pipefail
velest=$1
log=$2
work=$3
here=$(cd "$(dirname "$0")" && pwd)
py=/usr/bin/python3
mkdir -p "$work"
ip link show vcan0 >/dev/null

duration_s=$(awk -F'[() ]' 'NR==1{a=$2} {b=$2} END{printf "%d", b-a+1}' "$log")
cycles=$(( (duration_s + 2) * 200 ))

candump -L -r 8388608 vcan0 > "$work/bus.log" &
dump=$!
"$velest" run --can vcan0 --cycles "$cycles" --output mkf --weights "" > "$work/run.txt" 2>&1 &
run=$!
sleep 1
canplayer -I "$log" vcan0=can0
wait "$run" || { echo "velest run failed:"; cat "$work/run.txt"; kill "$dump"; exit 1; }
sleep 0.2
kill "$dump" || true
wait "$dump" 2>/dev/null || true
cat "$work/run.txt"
grep -q " 0 decode errors, 0 ring overflows, 0 kernel drops" "$work/run.txt" ||
  { echo "vcan_bench: FAIL: velest run lost or misread frames"; exit 1; }

"$py" "$here/compare_estimates.py" split "$work/bus.log" "$log" "$work/sensors.log" > "$work/t0.txt"
read -r t0_bus t0_log < "$work/t0.txt"
"$velest" replay "$work/sensors.log" --t0 "$t0_bus" --output mkf --weights "" --frames "$work/replay-arrivals.log" --quiet
"$velest" replay "$log" --t0 "$t0_log" --output mkf --weights "" --frames "$work/replay-log.log" --quiet
"$py" "$here/compare_estimates.py" compare "$work/bus.log" "$log" "$work/replay-arrivals.log" "$work/replay-log.log"
