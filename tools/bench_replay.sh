#!/usr/bin/env bash
# Replay speed of `velest replay` (issue 16: a 600 s drive at 1000x real time or more, float network,
# one core): simulates a drive with velest-sim, replays it with --out (the CSV the evaluation reads)
# for each output (mkf, gru, fused = the default), and prints the best of a few runs' CPU time
# (user + system) as x real time, then callgrind's instructions per 5 ms cycle of the whole replay
# (decode, ZOH, MKF, network, CSV) on a shorter drive of the same seed.
#   tools/bench_replay.sh [build-dir] [seconds] [runs]      (defaults: build/release 600 3)
# With VELEST_AGAINST=<another velest binary> (an older build, say), the two binaries' fused replays then take
# turns `runs` times more, and each one's CPU times are listed: a ratio measured in one run, whatever phase
# this VM's clock is in.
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
# CPU time (user + system) of one command to the microsecond: the rusage wait4 returns for that child alone
# (fork and exec by hand: subprocess's own start-up work lands in RUSAGE_CHILDREN, 0.1-0.2 s here).
cpu_seconds() {
  python3 -c 'import os, sys
pid = os.fork()
if pid == 0:
    fd = os.open(os.devnull, os.O_WRONLY)
    os.dup2(fd, 1)
    os.execv(sys.argv[1], sys.argv[1:])
_, status, ru = os.wait4(pid, 0)
if status != 0:
    sys.exit("bench_replay: %s failed" % sys.argv[1])
print("%.4f" % (ru.ru_utime + ru.ru_stime))' "$@"
}
declare -A best=()
for _ in $(seq "$runs"); do
  for output in mkf gru fused; do
    t=$(cpu_seconds "$velest" replay "$work/drive.log" --out "$work/e.csv" --output "$output" --quiet)
    best[$output]=$(awk -v a="$t" -v b="${best[$output]:-1e9}" 'BEGIN { print (a < b) ? a : b }')
  done
done
for output in mkf gru fused; do
  awk -v o="$output" -v t="${best[$output]}" -v s="$seconds" \
    'BEGIN { printf "  --output %-5s %7.3f s CPU  %7.0fx real time  %6.2f us per cycle\n", o, t, s / t, t / (s * 200) * 1e6 }'
done
if [ -n "${VELEST_AGAINST:-}" ]; then
  [ -x "$VELEST_AGAINST" ] || { echo "bench_replay: VELEST_AGAINST=$VELEST_AGAINST is not an executable" >&2; exit 1; }
  this="" that=""
  for _ in $(seq "$runs"); do
    that+=" $(cpu_seconds "$VELEST_AGAINST" replay "$work/drive.log" --out "$work/e.csv" --quiet)"
    this+=" $(cpu_seconds "$velest" replay "$work/drive.log" --out "$work/e.csv" --quiet)"
  done
  echo "fused replay, taking turns with $VELEST_AGAINST, s CPU per run:"
  echo "  $VELEST_AGAINST:$that"
  echo "  $velest:$this"
  awk -v a="$that" -v b="$this" 'BEGIN { na = split(a, x, " "); split(b, y, " "); r = 0;
    for (i = 1; i <= na; ++i) r += y[i] / x[i]; printf "  mean ratio of each turn: %.3f\n", r / na }'
fi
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
