#!/usr/bin/env bash
# The bench test of the README, on a real kernel CAN stack (label vcan: run
# inside user-mode-linux by the socketcan_uml test, or on any Linux with vcan0):
# canplayer plays a simulated drive into vcan0, `velest run --can vcan0`
# estimates from it and transmits, candump captures velest's frames, and the
# captured estimates must match `velest replay` of the same log (within the
# effects of timing: frames arrive when canplayer sends them, not on the log's
# exact time stamps).
#   vcan_bench.sh <velest> <drive.log> <work-dir>
set -euo pipefail
velest=$1
log=$2
work=$3
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$work"
ip link show vcan0 >/dev/null

duration_s=$(awk -F'[() ]' 'NR==1{a=$2} {b=$2} END{printf "%d", b-a+1}' "$log")
cycles=$(( (duration_s + 2) * 200 ))

# velest's own frames: 0x400-0x41F (estimate 0x400-0x402, diagnostics 0x410-0x412)
candump -L vcan0,400:7E0 > "$work/captured.log" &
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

"$velest" replay "$log" --output mkf --weights "" --frames "$work/replay.log" --quiet
/usr/bin/python3 "$here/compare_estimates.py" "$work/captured.log" "$work/replay.log"
