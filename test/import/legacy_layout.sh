#!/usr/bin/env bash
# A log in velest-can-1.0 (the layout before the velocity and motor-speed
# signals were widened, drivers/README.md "Layout versions") converted with
# drivers/legacy/velest-can-1.0.dbc by velest-import candump is byte for byte
# the same drive in today's layout: test/data/can/velest-can-1.0.head.log is
# the first 3000 frames of the sample drive as velest-sim wrote it in 1.0.
#   legacy_layout.sh <velest-import> <work-dir>
set -euo pipefail
import=$1
work=$2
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
echo "legacy_layout: 3000 frames of velest-can-1.0 converted to $(sed -n 's/^VERSION "\(.*\)"/\1/p' "$src/drivers/velest.dbc"), identical"
