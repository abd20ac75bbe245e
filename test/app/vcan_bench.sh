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
# With "outage", vcan0 goes down for 1 s after 10 s of the drive and comes back
# (canplayer resumes 1 s later): velest must keep running, count the outage,
# report the sensors invalid while none arrive (diagnostics frame) and recover,
# and still match the replay of what it received.
#   vcan_bench.sh <velest> <drive.log> <work-dir> [outage]
set -euo pipefail
velest=$1
log=$2
work=$3
mode=${4:-}
here=$(cd "$(dirname "$0")" && pwd)
py=/usr/bin/python3
mkdir -p "$work"
ip link show vcan0 >/dev/null

# candump must keep up with the whole drive on a loaded host: a 32 MiB socket
# buffer (raise the cap when root may; SO_RCVBUF is limited by rmem_max), and
# SCHED_FIFO 70 (below velest's 80) so that canplayer cannot outrun it.
sysctl -qw net.core.rmem_max=33554432 2>/dev/null || true
chrt -f 70 candump -L -D -r 33554432 vcan0 > "$work/bus.log" &
dump=$!
"$velest" run --can vcan0 --output mkf --weights "" > "$work/run.txt" 2>&1 &
run=$!
sleep 1
if [ "$mode" = outage ]; then
  split_at=$(awk -F'[() ]' 'NR==1{printf "%.6f", $2 + 10}' "$log")
  awk -F'[() ]' -v s="$split_at" '$2 < s' "$log" > "$work/part1.log"
  awk -F'[() ]' -v s="$split_at" '$2 >= s' "$log" > "$work/part2.log"
  canplayer -I "$work/part1.log" vcan0=can0
  ip link set vcan0 down
  sleep 1
  ip link set vcan0 up
  sleep 1
  canplayer -I "$work/part2.log" vcan0=can0
else
  canplayer -I "$log" vcan0=can0
fi
sleep 0.5
kill -INT "$run"  # the graceful stop, with its timing report
wait "$run" || { echo "velest run failed:"; cat "$work/run.txt"; kill "$dump"; exit 1; }
grep -q "stopped (signal)" "$work/run.txt" || { echo "vcan_bench: FAIL: velest run did not stop on SIGINT"; exit 1; }
sleep 0.2
kill "$dump" || true
wait "$dump" 2>/dev/null || true
cat "$work/run.txt"
grep -q " 0 decode errors, 0 ring overflows, 0 kernel drops" "$work/run.txt" ||
  { echo "vcan_bench: FAIL: velest run lost or misread frames"; exit 1; }
if [ "$mode" = outage ]; then
  grep -q -E " [1-9][0-9]* outages" "$work/run.txt" || { echo "vcan_bench: FAIL: velest run did not see the outage"; exit 1; }
fi

"$py" "$here/compare_estimates.py" split "$work/bus.log" "$log" "$work/sensors.log" > "$work/t0.txt"
read -r t0_bus t0_log < "$work/t0.txt"
received=$(sed -n 's/.* \([0-9]*\) frames received.*/\1/p' "$work/run.txt")
captured=$(wc -l < "$work/sensors.log")
[ "$captured" -eq "$received" ] ||
  { echo "vcan_bench: FAIL: candump captured $captured sensor frames, velest received $received: no comparison possible"; exit 1; }
"$velest" replay "$work/sensors.log" --t0 "$t0_bus" --cycles-at "$work/sensors.cycles.txt" --output mkf --weights "" \
  --frames "$work/replay-arrivals.log" --quiet
"$velest" replay "$log" --t0 "$t0_log" --output mkf --weights "" --frames "$work/replay-log.log" --quiet
"$py" "$here/compare_estimates.py" compare "$work/bus.log" "$log" "$work/replay-arrivals.log" "$work/replay-log.log" $mode
