#!/usr/bin/env bash
# Wake-up latency of velest's periodic loop against cyclictest (rt-tests), in
# the same run, as ratios of their p50 and p99.
#
#   tools/bench/loop-latency-vs-cyclictest.sh [--program velest|loop] [--build DIR] [--seconds 10]
#       [--rounds 3] [--prio 80] [--interval-us 5000] [--cpu N] [--load N] [--out DIR]
#
# Each round runs `cyclictest -m -p PRIO -i INTERVAL -D SECONDS -q -h ...` and
# velest's loop with the same priority, interval, duration and affinity, one
# after the other. --program velest (the default) is velest itself: `velest
# replay --realtime` of the sample drive, i.e. velest run's set-up, timer and
# whole cycle (ZOH, MKF, GRU, encoding) without the CAN socket, for the
# drive's 25 s (so --seconds, --interval-us and --cpu do not apply to it; the
# cyclictest rounds then last 25 s too). --program loop is velest-loop-latency
# (setup_realtime + PeriodicTimer<MonotonicClock> + run_periodic with no work,
# for any interval and duration). The order alternates
# between rounds so that a drift of the machine's noise does not favour
# either. Both write 1 us-bin histograms in cyclictest's --histfile format and
# both truncate latencies to whole microseconds; the percentiles of both
# come from the same awk code (nearest rank), per round and pooled over all
# rounds. --load N adds N busy SCHED_OTHER processes for the whole run.
# Needs SCHED_FIFO rights (root, CAP_SYS_NICE or RLIMIT_RTPRIO >= PRIO).
set -euo pipefail
cd "$(dirname "$0")/../.."

build=build/release
program=velest
seconds=10
rounds=3
prio=80
interval=5000
cpu=""
load=0
out=""
hist_us=100000

while [ $# -gt 0 ]; do
  case $1 in
    --build) build=$2; shift 2 ;;
    --program) program=$2; shift 2 ;;
    --seconds) seconds=$2; shift 2 ;;
    --rounds) rounds=$2; shift 2 ;;
    --prio) prio=$2; shift 2 ;;
    --interval-us) interval=$2; shift 2 ;;
    --cpu) cpu=$2; shift 2 ;;
    --load) load=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    -h|--help) sed -n "2,24p" "$0"; exit 0 ;;
    *) echo "loop-latency: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done

drive=test/data/sim/sample.log
case $program in
  loop) ours=$build/platform/bench/velest-loop-latency ;;
  velest)
    ours=$build/app/velest
    [ -z "$cpu" ] || { echo "loop-latency: --cpu applies to --program loop only (velest: [realtime].cpus)" >&2; exit 2; }
    [ "$interval" = 5000 ] || { echo "loop-latency: velest runs at 5000 us" >&2; exit 2; }
    seconds=$(awk -F'[() ]' 'NR==1{a=$2} {b=$2} END{printf "%d", b-a+0.5}' "$drive") ;;
  *) echo "loop-latency: --program velest|loop" >&2; exit 2 ;;
esac
[ -x "$ours" ] || { echo "loop-latency: $ours not built (cmake --build $build)" >&2; exit 1; }
command -v cyclictest >/dev/null || { echo "loop-latency: cyclictest not found (apt-get install rt-tests, or tools/setup-debian.sh)" >&2; exit 1; }
[ -n "$out" ] || out=$(mktemp -d /tmp/velest-loop-latency.XXXXXX)
mkdir -p "$out"

ct_args=(-m -p "$prio" -i "$interval" -D "$seconds" -q -h "$hist_us")
our_args=(--prio "$prio" --interval-us "$interval" --seconds "$seconds" --histogram-us "$hist_us")
if [ -n "$cpu" ]; then
  ct_args+=(-a "$cpu")
  our_args+=(--cpu "$cpu")
fi

load_pids=()
cleanup() { for p in "${load_pids[@]}"; do kill "$p" 2>/dev/null || true; done; }
trap cleanup EXIT
for ((i = 0; i < load; i++)); do
  bash -c 'while :; do :; done' &
  load_pids+=($!)
done

# percentiles FILE... : pooled "n p50 p99 max overflows" of cyclictest-format histograms (us).
percentiles() {
  awk '
    /^[0-9]+ [0-9]+$/ { c[$1 + 0] += $2; n += $2; if ($1 + 0 > top) top = $1 + 0; next }
    /^# Histogram Overflows:/ { ov += $4; next }
    /^# Max Latencies:/ { if ($4 + 0 > mx) mx = $4 + 0; next }
    function pct(p,   rank, seen, v) {
      rank = p / 100 * (n + ov); if (rank > int(rank)) rank = int(rank) + 1; if (rank < 1) rank = 1
      seen = 0
      for (v = 0; v <= top; v++) { seen += c[v]; if (seen >= rank) return v }
      return ">" top
    }
    END { printf "%d %s %s %d %d\n", n + ov, pct(50), pct(99), mx, ov }' "$@"
}

echo "loop-latency: $program ($ours), $rounds rounds of ${seconds} s, SCHED_FIFO $prio, interval $interval us${cpu:+, CPU $cpu}, $load load processes; files in $out"
echo "$(uname -srv); $(nproc) CPUs; $(cyclictest --help 2>&1 | head -1)"
ratio() { awk -v a="$1" -v b="$2" 'BEGIN { if (a ~ /^>/ || b ~ /^>/ || b == 0) print "n/a"; else printf "%.2f", a / b }'; }
printf '%-6s %-12s %9s %7s %7s %7s %6s\n' round program samples p50_us p99_us max_us ovfl
run_cyclictest() { cyclictest "${ct_args[@]}" --histfile="$out/cyclictest.$1.hist" >"$out/cyclictest.$1.log" 2>&1; }
run_ours() {
  if [ "$program" = velest ]; then
    "$ours" replay "$drive" --realtime --rt-priority "$prio" --histfile "$out/velest.$1.hist" >"$out/velest.$1.log" 2>&1
  else
    "$ours" "${our_args[@]}" --histfile "$out/velest.$1.hist" >"$out/velest.$1.log" 2>&1
  fi
}
r50=()
r99=()
for ((r = 1; r <= rounds; r++)); do
  if ((r % 2 == 1)); then run_cyclictest "$r"; run_ours "$r"; else run_ours "$r"; run_cyclictest "$r"; fi
  read -r cn cp50 cp99 cmx cov < <(percentiles "$out/cyclictest.$r.hist")
  read -r vn vp50 vp99 vmx vov < <(percentiles "$out/velest.$r.hist")
  printf '%-6s %-12s %9s %7s %7s %7s %6s\n' "$r" cyclictest "$cn" "$cp50" "$cp99" "$cmx" "$cov" \
    "$r" velest "$vn" "$vp50" "$vp99" "$vmx" "$vov"
  r50+=("$(ratio "$vp50" "$cp50")")
  r99+=("$(ratio "$vp99" "$cp99")")
done
read -r cn cp50 cp99 cmx cov < <(percentiles "$out"/cyclictest.*.hist)
read -r vn vp50 vp99 vmx vov < <(percentiles "$out"/velest.*.hist)
printf '%-6s %-12s %9s %7s %7s %7s %6s\n' all cyclictest "$cn" "$cp50" "$cp99" "$cmx" "$cov" all velest "$vn" "$vp50" "$vp99" "$vmx" "$vov"
echo "ratio velest/cyclictest per round: p50 ${r50[*]}; p99 ${r99[*]}"
echo "ratio velest/cyclictest (pooled): p50 $(ratio "$vp50" "$cp50")  p99 $(ratio "$vp99" "$cp99")  max $(ratio "$vmx" "$cmx")"
grep -h -E '^\s+\[(DENIED|PARTIAL)\]' "$out"/velest.*.log | sort -u | sed 's/^/velest set-up: /' || true
