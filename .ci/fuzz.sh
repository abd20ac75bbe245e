#!/usr/bin/env bash
# Fuzzes every parser with libFuzzer (Debian's clang-14, ASan + UBSan) for a
# bounded time: the CAN frame decoders, the candump parser, the run-time DBC
# loader, the TOML configuration, replay's --cycles-at file, the .vnn weights
# loader, the .vfeat feature files, velest-import's mapping, CSV and unit
# parsers, the truth / target CSV readers and the simulator's track CSV.
# Builds the fuzz preset into build/fuzz (every velest_add_fuzzer target) and
# runs each on a copy of its committed seed corpus (test/<module>/fuzz/corpus/<target>/,
# plus the repository's real files of that kind); exits non-zero if any target
# crashes or a sanitizer reports.
#   .ci/fuzz.sh [total-seconds]     (default 60, split over the targets)
set -euo pipefail
cd "$(dirname "$0")/.."
total=${1:-${VELEST_FUZZ_SECONDS:-60}}
cxx=${VELEST_FUZZ_CXX:-clang++-14}
command -v "$cxx" >/dev/null || { echo "fuzz: $cxx not found (apt-get install clang libclang-rt-14-dev)" >&2; exit 1; }
build=build/fuzz
cmake --preset fuzz -DCMAKE_CXX_COMPILER="$cxx" >"$build.configure.log" 2>&1 ||
  { tail -n 40 "$build.configure.log"; exit 1; }
cmake --build --preset fuzz -j "${VELEST_FUZZ_JOBS:-2}" >"$build.build.log" 2>&1 || { tail -n 60 "$build.build.log"; exit 1; }

mapfile -t targets < <(find "$build/test" -type f -name 'fuzz_*' -perm -u+x | sort)
[ "${#targets[@]}" -gt 0 ] || { echo "fuzz: no fuzz target was built" >&2; exit 1; }

# The repository's own files of each kind join the committed seeds.
extra_seeds() {
  case "$1" in
    fuzz_dbc) echo drivers/velest.dbc test/data/can/team.dbc ;;
    fuzz_candump) echo test/data/can/*.log 2>/dev/null ;;
    fuzz_config) echo app/config/fs-car.toml ;;
    fuzz_weights) echo nn/models/*.vnn test/data/nn/*.vnn ;;
    fuzz_feature_file) echo test/data/nn/*.vfeat ;;
    fuzz_import_mapping) echo test/data/can/team.map tools/import/example/*.toml ;;
    fuzz_truth_csv) echo test/data/sim/sample.truth.csv ;;
  esac
}

per=$(( total / ${#targets[@]} ))
[ "$per" -ge 1 ] || per=1
status=0
summary=()
for bin in "${targets[@]}"; do
  t=$(basename "$bin")
  seeds=$(find test -type d -path "*/fuzz/corpus/$t" | head -n1)
  [ -n "$seeds" ] || { echo "fuzz: $t has no committed seed corpus (test/<module>/fuzz/corpus/$t/)" >&2; exit 1; }
  corpus="$build/corpus/$t"
  mkdir -p "$corpus"
  cp -f "$seeds"/* "$corpus"/
  for f in $(extra_seeds "$t"); do
    [ -f "$f" ] && cp -f "$f" "$corpus/"
  done
  log="$build/$t.log"
  echo "fuzz: $t for ${per} s ($(ls "$corpus" | wc -l) inputs to start from)"
  if TMPDIR="$build" "$bin" -max_total_time="$per" -print_final_stats=1 -timeout=10 -rss_limit_mb=1024 \
      -max_len=65536 -artifact_prefix="$build/$t-" "$corpus" >"$log" 2>&1; then
    result=ok
  else
    result=FAIL
    status=1
    tail -n 40 "$log"
  fi
  execs=$(grep -Eo 'stat::number_of_executed_units: *[0-9]+' "$log" | grep -Eo '[0-9]+$' || echo "?")
  cov=$(grep -Eo 'cov: [0-9]+' "$log" | tail -n1 | grep -Eo '[0-9]+' || echo "?")
  summary+=("$(printf '%-20s %-4s %10s executions  coverage %s' "$t" "$result" "$execs" "$cov")")
done
echo "fuzz: summary (${per} s per target)"
printf '  %s\n' "${summary[@]}"
exit $status
