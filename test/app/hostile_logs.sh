#!/usr/bin/env bash
# velest replay on hostile input, as a new user would feed it: each case must
# end promptly with bounded output and say in a line or two what it found.
#   - a frame stamped in the year 2100 appended to a drive (was: ran for ever,
#     filling the disk);
#   - a one-hour gap in the middle of the drive (was: 720,000 empty cycles);
#   - the drive's lines in reverse order (was: silently 1 cycle);
#   - a CAN FD log (was: one message per line, uncapped);
#   - --weights naming a directory (was: uncaught std::ios_base::failure, exit 134);
#   - [estimator] max_gap_s out of range (one line naming the key);
#   - a velest-can-1.0 log (was: decoded silently wrong as velest-can-2.0): one line naming the
#     layouts and the fix; with the 1.0 DBC in the configuration it replays.
#   hostile_logs.sh <velest> <drive.log> <work-dir>
set -euo pipefail
: "${VELEST_SOURCE_DIR:?set VELEST_SOURCE_DIR to the source tree}"
velest=$1
log=$2
work=$3
mkdir -p "$work"
cd "$work"
fail() {
  echo "hostile_logs: FAIL: $*" >&2
  exit 1
}
rows() { grep -vc '^#' "$1"; }
base_rows=$(awk -F'[() ]' 'NR==1{a=$2} {b=$2} END{printf "%d", (b - a) / 0.005 + 2}' "$log")

# 1. a frame stamped far in the future
awk '{print} END{print "(4102444800.000000) can0 100#0000000000000000"}' "$log" > future.log
rc=0
timeout 60 "$velest" replay future.log --output mkf --weights "" --out future.csv --frames future.out.log \
  2> future.err || rc=$?
[ "$rc" -eq 0 ] || fail "future-stamped frame: exit $rc (124: ran past 60 s); $(tail -n 3 future.err)"
n=$(rows future.csv)
[ "$n" -le $((base_rows + 2)) ] || fail "future-stamped frame: $n rows of estimates for a drive of $base_rows cycles"
grep -q "1 gap and 0 jumps back in log time beyond \[estimator\].max_gap_s = 5.000 s" future.err ||
  fail "future-stamped frame: no gap reported: $(cat future.err)"
grep -q "estimator resets 1" future.err || fail "future-stamped frame: the estimator was not reset: $(cat future.err)"

# 2. a one-hour gap in the middle
awk -F'[() ]' 'NR==1{s=$2+12} {if ($2 >= s) { t=sprintf("%.6f", $2 + 3600); sub(/\([0-9.]+\)/, "(" t ")") } print}' \
  "$log" > gap.log
rc=0
timeout 60 "$velest" replay gap.log --output mkf --weights "" --out gap.csv 2> gap.err || rc=$?
[ "$rc" -eq 0 ] || fail "one-hour gap: exit $rc; $(tail -n 3 gap.err)"
n=$(rows gap.csv)
[ "$n" -le $((base_rows + 2)) ] || fail "one-hour gap: $n rows of estimates for a drive of $base_rows cycles"
grep -q "1 gap and 0 jumps back" gap.err || fail "one-hour gap: not reported: $(cat gap.err)"
grep -q "first at line [0-9]*, stamped +3599.99[0-9]* s from the cycle before it" gap.err || fail "one-hour gap: the gap's size is not reported: $(cat gap.err)"

# 2b. --t0 well before the first frame (a capture's grid): not a gap, the grid starts there
rc=0
"$velest" replay "$log" --output mkf --weights "" --t0 "$(awk -F'[() ]' 'NR==1{printf "%.6f", $2 - 20}' "$log")" \
  --out early.csv 2> early.err || rc=$?
[ "$rc" -eq 0 ] || fail "--t0 20 s early: exit $rc; $(tail -n 3 early.err)"
grep -q "gap" early.err && fail "--t0 20 s early: taken for a gap: $(cat early.err)"
n=$(rows early.csv)
[ "$n" -ge $((base_rows + 3999)) ] || fail "--t0 20 s early: $n rows, expected the 4,000 cycles before the first frame too"

# 3. the drive backwards
tac "$log" > reversed.log
rc=0
timeout 60 "$velest" replay reversed.log --output mkf --weights "" --out reversed.csv 2> reversed.err || rc=$?
[ "$rc" -eq 0 ] || fail "reversed log: exit $rc; $(tail -n 3 reversed.err)"
total=$(wc -l < "$log")
grep -q "reversed.log: $((total - 1)) frames stamped earlier than the frame before them (first at line 2" reversed.err ||
  fail "reversed log: backwards stamps not reported: $(cat reversed.err)"
n=$(rows reversed.csv)
[ "$n" -le $((base_rows / 100)) ] || fail "reversed log: $n cycles run on a log in reverse"

# 4. a CAN FD log: the first few lines are shown, then a summary
awk -F'[() ]' '{printf "(%s) can0 123##1%s\n", $2, "00112233445566778899AABBCCDDEEFF"}' "$log" > fd.log
echo "(1780308100.000000) can0 100#0000000000000000" >> fd.log
rc=0
timeout 60 "$velest" replay fd.log --output mkf --weights "" 2> fd.err || rc=$?
[ "$rc" -eq 0 ] || fail "CAN FD log: exit $rc; $(tail -n 3 fd.err)"
[ "$(wc -l < fd.err)" -le 12 ] || fail "CAN FD log: $(wc -l < fd.err) lines of messages: $(head -n 20 fd.err)"
grep -q "fd.log: $total malformed lines skipped ($total CAN FD frames are not supported)" fd.err ||
  fail "CAN FD log: no summary: $(cat fd.err)"

# 5. --weights naming a directory
rc=0
"$velest" replay "$log" --weights "$work" --output gru 2> dir.err || rc=$?
[ "$rc" -eq 1 ] || fail "--weights <directory>: exit $rc (134: abort), expected 1: $(cat dir.err)"
grep -q "$work: is a directory, not a file" dir.err || fail "--weights <directory>: $(cat dir.err)"
[ "$(wc -l < dir.err)" -le 2 ] || fail "--weights <directory>: more than one line: $(cat dir.err)"

# 6. max_gap_s out of range
sed 's/^max_gap_s = .*/max_gap_s = 0.0/' "$VELEST_SOURCE_DIR/app/config/fs-car.toml" > bad.toml
grep -q '^max_gap_s = 0.0' bad.toml || fail "app/config/fs-car.toml has no max_gap_s"
rc=0
"$velest" replay "$log" --config bad.toml 2> badcfg.err || rc=$?
[ "$rc" -eq 1 ] || fail "max_gap_s = 0: exit $rc: $(cat badcfg.err)"
grep -q "\[estimator\].max_gap_s" badcfg.err || fail "max_gap_s = 0: the key is not named: $(cat badcfg.err)"
# 7. a velest-can-1.0 log read with today's layout, then with its own DBC
old="$VELEST_SOURCE_DIR/test/data/can/velest-can-1.0.head.log"
rm -f old.csv
rc=0
"$velest" replay "$old" --output mkf --weights "" --out old.csv 2> old.err || rc=$?
[ "$rc" -eq 1 ] || fail "velest-can-1.0 log: exit $rc, expected 1: $(cat old.err)"
[ ! -e old.csv ] || fail "velest-can-1.0 log: estimates written before the refusal"
grep -q "velest-can-1.0.head.log: [0-9]* of the first [0-9]* consecutive inverter frames change the motor speed" old.err ||
  fail "velest-can-1.0 log: the refusal does not give the figures: $(cat old.err)"
grep -q "velest's own is velest-can-2.0). A velest-can-1.0 log reads so" old.err &&
  grep -q "drivers/legacy/velest-can-1.0.dbc" old.err || fail "velest-can-1.0 log: the fix is not named: $(cat old.err)"
[ "$(grep -vc '^velest: velest.dbc\|^velest: no weights\|^velest: .*output' old.err)" -le 1 ] ||
  fail "velest-can-1.0 log: more than one line of refusal: $(cat old.err)"
sed "s#^dbc = \"\"#dbc = \"$VELEST_SOURCE_DIR/drivers/legacy/velest-can-1.0.dbc\"#" \
  "$VELEST_SOURCE_DIR/app/config/fs-car.toml" > legacy.toml
grep -q "^dbc = \"$VELEST_SOURCE_DIR/drivers/legacy" legacy.toml || fail "app/config/fs-car.toml has no dbc = \"\""
rc=0
"$velest" replay "$old" --config legacy.toml --output mkf --weights "" --out old.csv 2> legacy.err || rc=$?
[ "$rc" -eq 0 ] || fail "velest-can-1.0 log with its DBC: exit $rc: $(cat legacy.err)"
[ "$(rows old.csv)" -gt 500 ] || fail "velest-can-1.0 log with its DBC: $(rows old.csv) rows"
# 8. the log on stdin ("-"): the layout check reads its start, and the replay reads those bytes again
"$velest" replay "$log" --quiet --out file.csv
"$velest" replay - --quiet --out stdin.csv < "$log"
cmp -s file.csv stdin.csv || fail "replay of stdin differs from the replay of the file"
cat "$log" | "$velest" replay - --quiet --out pipe.csv
cmp -s file.csv pipe.csv || fail "replay of a pipe differs from the replay of the file"
rm -f old.csv
rc=0
"$velest" replay - --output mkf --weights "" --out old.csv < "$old" 2> oldin.err || rc=$?
[ "$rc" -eq 1 ] || fail "velest-can-1.0 log on stdin: exit $rc, expected 1: $(cat oldin.err)"
[ ! -e old.csv ] || fail "velest-can-1.0 log on stdin: estimates written before the refusal"
grep -q "^velest: stdin: [0-9]* of the first [0-9]* consecutive inverter frames" oldin.err ||
  fail "velest-can-1.0 log on stdin: $(cat oldin.err)"
# 9. the usage and the --output error name every output policy, the default (fused) first
rc=0
"$velest" replay "$log" --output bogus 2> policy.err || rc=$?
[ "$rc" -ne 0 ] || fail "--output bogus accepted"
grep -q "expected one of fused, mkf, gru, gru_with_mkf_fallback" policy.err || fail "--output bogus: $(cat policy.err)"
grep -q -- "--output fused|mkf|gru|gru_with_mkf_fallback" policy.err || fail "usage: $(cat policy.err)"
echo "hostile_logs: ok"
