#!/usr/bin/env bash
# Runs every Google Benchmark program of the bench build, then counts
# instructions per benchmark with callgrind (repeatable on noisy machines).
#   tools/bench.sh [build-dir] [benchmark-filter]     (build/release for the release preset)
# Then the GRU step's instructions per kernel (count_gru, callgrind) beside the RTNeural stand-in, and
# the same under qemu-user for the ARM builds where build/aarch64 or build/armhf has count_gru; the
# whole cycle's (count_cycle) on x86-64 and, where built, on the ARM builds.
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
# GRU step instructions per kernel, beside the RTNeural stand-in (bench_gru's Eigen GRU) in the same
# binary, so with the same flags (nn/bench/count_gru.cpp; nn/README.md has the tables).
gru_counts() {  # gru_counts <label> <count command...>: prints one line per network and kernel
  local label=$1; shift
  for net in rnn1 fixed1 rnn2 fixed2; do
    for k in $GRU_KERNELS; do
      echo "gru step ($label, $net, $k kernel): $(count_one "$@" --kernel=$k $net) instructions"
    done
  done
  echo "gru step ($label, RTNeural stand-in, Eigen GRU(13->64)+Dense): $(count_one "$@" eigen) instructions"
}
count=$build/nn/count_gru
if command -v valgrind >/dev/null && [ -x "$count" ]; then
  n=1000
  count_one() {  # instructions per step of count_gru's counted function
    local ir
    ir=$(valgrind --tool=callgrind --callgrind-out-file=/dev/null --toggle-collect='*count_steps*' "$@" $n 2>&1 \
      | sed -n 's/.*Collected : //p')
    echo $((ir / n))
  }
  GRU_KERNELS="sse2 avx2" gru_counts x86-64 "$count"
fi
# The ARM builds (cmake --preset aarch64|armhf, targets count_gru and count_cycle), counted under
# qemu-user: the difference of N and 0 steps or cycles (tools/qemu_icount.py), the start-up cancelling;
# the same method for velest and the stand-in.
for arch in aarch64 armhf; do
  case $arch in
    aarch64) qemu=(qemu-aarch64-static -L /usr/aarch64-linux-gnu) ;;
    armhf) qemu=(qemu-arm-static -L /usr/arm-linux-gnueabihf) ;;
  esac
  qemu_diff() {  # qemu_diff <n> <program> <args...>: instructions of (args n) minus (args 0), per n
    local n=$1 a b; shift
    a=$(tools/qemu_icount.py "${qemu[@]}" -- "$@" "$n" 2>/dev/null)
    b=$(tools/qemu_icount.py "${qemu[@]}" -- "$@" 0 2>/dev/null)
    echo $(((a - b) / n))
  }
  count=build/$arch/nn/count_gru
  if [ -x "$count" ]; then
    count_one() { qemu_diff 200 "$@"; }
    GRU_KERNELS="neon" gru_counts "$arch" "$count"
  fi
  # Whole cycles of velest run's loop thread (app/bench/count_cycle.cpp): the first 1000 of the sample drive.
  cycle=build/$arch/app/count_cycle
  if [ -x "$cycle" ]; then
    for which in mkf float fixed fused fused_fixed; do
      echo "cycle ($arch, $which): $(qemu_diff 1000 "$cycle" $which) instructions per 5 ms cycle (qemu-user, the first 1000 cycles of the sample drive)"
    done
  fi
done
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
# The same first 1000 cycles as the ARM builds' counts above (app/count_cycle, callgrind).
cycle="$build/app/count_cycle"
if command -v valgrind >/dev/null && [ -x "$cycle" ]; then
  n=1000
  for which in mkf float fixed fused fused_fixed; do
    ir=$(valgrind --tool=callgrind --callgrind-out-file=/dev/null --toggle-collect='*count_cycles*' \
      "$cycle" $which $n 2>&1 | sed -n 's/.*Collected : //p')
    echo "cycle (x86-64, $which): $((ir / n)) instructions per 5 ms cycle (callgrind, the first $n cycles of the sample drive)"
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
