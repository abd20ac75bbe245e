#!/usr/bin/env bash
# Runs every Google Benchmark program of the bench build, then counts
# instructions per benchmark with callgrind (repeatable on noisy machines).
#   tools/bench.sh [build-dir] [benchmark-filter]     (build/release for the release preset)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/bench}
filter=${2:-.}
mapfile -t benches < <(find "$build" -type f -executable -name 'bench_*' | sort)
[ ${#benches[@]} -gt 0 ] || { echo "bench: no bench_* programs in $build (cmake --preset bench && cmake --build --preset bench)" >&2; exit 1; }
for b in "${benches[@]}"; do
  echo "== $b"
  "$b" --benchmark_filter="$filter" --benchmark_min_time=0.2
done
if command -v valgrind >/dev/null; then
  for b in "${benches[@]}"; do
    echo "== callgrind: $b (instructions for the whole run; see each benchmark's counters for per-call figures)"
    valgrind --tool=callgrind --callgrind-out-file=/dev/null "$b" --benchmark_filter="$filter" \
      --benchmark_min_time=0.01 2>&1 | grep -E 'Collected|refs' || true
  done
fi
# Whole-cycle instructions of velest run's loop thread (app/bench/bench_cycle.cpp).
cycle="$build/app/bench_cycle"
if command -v valgrind >/dev/null && [ -x "$cycle" ]; then
  n=5000
  for which in mkf float fixed fused fused_fixed; do
    ir=$(valgrind --tool=callgrind --callgrind-out-file=/dev/null --toggle-collect='*count_cycles*' \
      "$cycle" --count-cycles=$which $n 2>&1 | sed -n 's/.*Collected : //p')
    echo "cycle ($which): $((ir / n)) instructions per 5 ms cycle (callgrind, $n cycles of the sample drive)"
  done
fi
# MKF step instructions, the paper's model against the default single-track one (estimation/bench/bench_mkf.cpp).
mkf="$build/estimation/bench_mkf"
if command -v valgrind >/dev/null && [ -x "$mkf" ]; then
  n=4096
  for model in paper single_track; do
    ir=$(valgrind --tool=callgrind --callgrind-out-file=/dev/null --toggle-collect='*count_steps*' \
      "$mkf" --count-steps=$model $n 2>&1 | sed -n 's/.*Collected : //p')
    echo "mkf step ($model): $((ir / n)) instructions per step (callgrind, $n steps at the sensors' rates)"
  done
fi
# Replay speed of a 600 s drive, x real time, and the replay's instructions per cycle (tools/bench_replay.sh).
if [ -x "$build/app/velest" ] && [ -x "$build/tools/sim/velest-sim" ]; then
  tools/bench_replay.sh "$build"
fi
