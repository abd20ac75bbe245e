#!/usr/bin/env bash
# Fuzzes the CAN layer with libFuzzer (Debian's clang-14) for a bounded time:
# the frame decoders and the candump parser (and the run-time DBC parser when
# present). Builds into build/fuzz; exits non-zero if any target crashes or a
# sanitizer (ASan, UBSan) reports.
#   .ci/fuzz.sh [total-seconds]     (default 60, split over the targets)
set -euo pipefail
cd "$(dirname "$0")/.."
total=${1:-${VELEST_FUZZ_SECONDS:-60}}
cxx=${VELEST_FUZZ_CXX:-clang++-14}
command -v "$cxx" >/dev/null || { echo "fuzz: $cxx not found (apt-get install clang libclang-rt-14-dev)" >&2; exit 1; }
build=build/fuzz
mkdir -p "$build/obj"

flags=(-std=c++20 -O1 -g -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=all
  -Idrivers/include -Iplatform/include)
lib=(drivers/src/can_layout.cpp drivers/src/codec.cpp drivers/src/velest_db_layout.cpp drivers/src/candump.cpp)
[ -f drivers/src/dbc_loader.cpp ] && lib+=(drivers/src/dbc_loader.cpp)
objs=()
for src in "${lib[@]}"; do
  obj="$build/obj/$(basename "${src%.cpp}").o"
  "$cxx" "${flags[@]}" -fsanitize=fuzzer-no-link -c "$src" -o "$obj"
  objs+=("$obj")
done

targets=()
for src in test/drivers/fuzz/fuzz_*.cpp; do
  t=$(basename "${src%.cpp}")
  "$cxx" "${flags[@]}" -fsanitize=fuzzer "$src" "${objs[@]}" -o "$build/$t"
  targets+=("$t")
done

# seed corpora: valid inputs so the fuzzer starts past the first checks
mkdir -p "$build/corpus/fuzz_candump" "$build/corpus/fuzz_decode" "$build/corpus/fuzz_dbc"
printf '(1436509052.249713) can0 123#DEADBEEF\n(0.5) vcan1 12345678#0011\n(1.000001) can0 321#R\n' \
  >"$build/corpus/fuzz_candump/seed1"
printf '(1.0) can0 100#00.11.22.33.44.55.66.77\n(1.0) can0 20000004#0004000000000000\n' >"$build/corpus/fuzz_candump/seed2"
[ -f drivers/velest.dbc ] && cp drivers/velest.dbc "$build/corpus/fuzz_dbc/velest.dbc"

per=$(( total / ${#targets[@]} ))
[ "$per" -ge 1 ] || per=1
status=0
summary=()
for t in "${targets[@]}"; do
  log="$build/$t.log"
  corpus="$build/corpus/$t"
  mkdir -p "$corpus"
  echo "fuzz: $t for ${per} s"
  if "$build/$t" -max_total_time="$per" -print_final_stats=1 -timeout=10 -rss_limit_mb=1024 \
      -artifact_prefix="$build/$t-" "$corpus" >"$log" 2>&1; then
    result=ok
  else
    result=FAIL
    status=1
    tail -n 40 "$log"
  fi
  execs=$(grep -Eo 'stat::number_of_executed_units: *[0-9]+' "$log" | grep -Eo '[0-9]+$' || echo "?")
  cov=$(grep -Eo 'cov: [0-9]+' "$log" | tail -n1 | grep -Eo '[0-9]+' || echo "?")
  summary+=("$(printf '%-14s %-4s %10s executions  coverage %s' "$t" "$result" "$execs" "$cov")")
done
echo "fuzz: summary (${per} s per target)"
printf '  %s\n' "${summary[@]}"
exit $status
