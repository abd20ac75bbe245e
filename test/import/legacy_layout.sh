#!/usr/bin/env bash
# A log in velest-can-1.0 (the layout before the velocity and motor-speed
# signals were widened, drivers/README.md "Layout versions") converted with
# drivers/legacy/velest-can-1.0.dbc by velest-import candump is byte for byte
# the same drive in today's layout: test/data/can/velest-can-1.0.head.log is
# the first 3000 frames of the sample drive as velest-sim wrote it in 1.0.
# Read with today's layout instead, velest-import and velest-features refuse it in one line
# naming the layouts (app::check_log_layout: its motor speeds jump as no motor's do).
#   legacy_layout.sh <velest-import> <work-dir> <velest-features>
set -euo pipefail
import=$1
work=$2
features=$3
src=$(cd "$(dirname "$0")/../.." && pwd)
rm -rf "$work"
mkdir -p "$work"
sed "s#^dbc = \"\"#dbc = \"$src/drivers/legacy/velest-can-1.0.dbc\"#" "$src/app/config/fs-car.toml" > "$work/legacy.toml"
grep -q "^dbc = \"$src/drivers/legacy" "$work/legacy.toml"
"$import" candump --config "$work/legacy.toml" --out "$work/converted" "$src/test/data/can/velest-can-1.0.head.log"
head -3000 "$src/test/data/sim/sample.log" > "$work/expected.log"
if ! cmp "$work/converted.log" "$work/expected.log"; then
  echo "legacy_layout: the converted log differs from test/data/sim/sample.log's first 3000 frames" >&2
  exit 1
fi
# Read as today's layout, the old log is not the same drive (why the note in drivers/README.md).
if cmp -s "$src/test/data/can/velest-can-1.0.head.log" "$work/expected.log"; then
  echo "legacy_layout: the 1.0 log equals today's layout: the layouts no longer differ" >&2
  exit 1
fi
old_log="$src/test/data/can/velest-can-1.0.head.log"
for tool in import features; do
  rc=0
  if [ "$tool" = import ]; then
    "$import" candump --config "$src/app/config/fs-car.toml" --out "$work/wrong" "$old_log" 2>"$work/wrong.err" || rc=$?
  else
    "$features" --log "$old_log" --out "$work/wrong.vfeat" 2>"$work/wrong.err" || rc=$?
  fi
  if [ "$rc" -ne 1 ] || ! grep -q "velest-can-1.0.head.log: [0-9]* of the first [0-9]* consecutive inverter frames" \
    "$work/wrong.err" || ! grep -q "velest's own is velest-can-2.0). A velest-can-1.0 log reads so" "$work/wrong.err"; then
    echo "legacy_layout: velest-$tool on the 1.0 log with today's layout: exit $rc, expected 1 and the layouts named:" >&2
    cat "$work/wrong.err" >&2
    exit 1
  fi
done
if [ -e "$work/wrong.log" ] || [ -e "$work/wrong.vfeat" ]; then
  echo "legacy_layout: a refused conversion wrote its output" >&2
  exit 1
fi
echo "legacy_layout: 3000 frames of velest-can-1.0 converted to $(sed -n 's/^VERSION "\(.*\)"/\1/p' "$src/drivers/velest.dbc"), identical"
