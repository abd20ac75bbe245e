#!/usr/bin/env bash
# Replay speed of `velest replay` (issue 16: a 600 s drive at 1000x real time or more, float network,
# one core): simulates a drive with velest-sim, replays it with --out (the CSV the evaluation reads)
# for each output (mkf, gru, fused = the default), and prints the best of a few runs' CPU time
# (user + system) as x real time, then callgrind's instructions per 5 ms cycle of the whole replay
# (decode, ZOH, MKF, network, CSV) on a shorter drive of the same seed.
#   tools/bench_replay.sh [build-dir] [seconds] [runs]      (defaults: build/release 600 3)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/release}
seconds=${2:-600}
runs=${3:-3}
velest="$build/app/velest"
sim="$build/tools/sim/velest-sim"
for b in "$velest" "$sim"; do
  [ -x "$b" ] || { echo "bench_replay: no $b (cmake --build --preset <preset> --target velest velest-sim)" >&2; exit 1; }
done
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$sim" drive --out "$work/drive" --track autocross --duration "$seconds" --seed 7 >/dev/null
echo "replay of a ${seconds} s drive (velest-sim drive --track autocross --seed 7), $build, best of $runs runs, CPU time (user + sys):"
# The outputs take turns, run by run: on a VM whose clock boosts for a while and then slows, the output
# measured first would otherwise look faster.
declare -A best=()
for _ in $(seq "$runs"); do
  for output in mkf gru fused; do
    t=$( { /usr/bin/time -f '%U %S' "$velest" replay "$work/drive.log" --out "$work/e.csv" --output "$output" --quiet; } 2>&1 |
      awk 'END { printf "%.3f", $1 + $2 }')
    best[$output]=$(awk -v a="$t" -v b="${best[$output]:-1e9}" 'BEGIN { print (a < b) ? a : b }')
  done
done
for output in mkf gru fused; do
  awk -v o="$output" -v t="${best[$output]}" -v s="$seconds" \
    'BEGIN { printf "  --output %-5s %7.3f s CPU  %7.0fx real time  %6.2f us per cycle\n", o, t, s / t, t / (s * 200) * 1e6 }'
done
if command -v valgrind >/dev/null; then
  short=60
  "$sim" drive --out "$work/short" --track autocross --duration "$short" --seed 7 >/dev/null
  echo "callgrind, the whole replay of a ${short} s drive (same seed), instructions per 5 ms cycle:"
  for output in mkf gru fused; do
    ir=$(valgrind --tool=callgrind --callgrind-out-file=/dev/null "$velest" replay "$work/short.log" --out "$work/e.csv" \
      --output "$output" --quiet 2>&1 | sed -n 's/.*Collected : //p')
    echo "  --output $output: $((ir / (short * 200))) instructions per cycle"
  done
fi
