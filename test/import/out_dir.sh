#!/usr/bin/env bash
# velest-import candump and export --out into a folder that does not exist yet: the folder is
# made (as velest-sim drive --out makes its own); where it cannot be (a parent is a file), one
# error line names the folder and the reason, and the exit status is 1.
#   out_dir.sh <velest-import> <work-dir>
set -euo pipefail
import=$1
work=$2
src=$(cd "$(dirname "$0")/../.." && pwd)
rm -rf "$work"
mkdir -p "$work"
head -2000 "$src/test/data/sim/sample.log" > "$work/in.log"
if ! "$import" candump --config "$src/app/config/fs-car.toml" --out "$work/new/deeper/drive" "$work/in.log" \
  2>"$work/candump.err"; then
  echo "out_dir: candump --out into a missing folder failed:" >&2
  cat "$work/candump.err" >&2
  exit 1
fi
for f in drive.log drive.truth.csv drive.meta.toml; do
  if [ ! -s "$work/new/deeper/$f" ]; then
    echo "out_dir: candump --out $work/new/deeper/drive wrote no $f" >&2
    cat "$work/candump.err" >&2
    exit 1
  fi
done
"$import" export --mapping "$src/tools/import/example/team-logger.toml" --log "$work/in.log" --out "$work/exported/x/drive.csv" \
  2>"$work/export.err" || { cat "$work/export.err" >&2; exit 1; }
[ -s "$work/exported/x/drive.csv" ] || { echo "out_dir: export wrote no $work/exported/x/drive.csv" >&2; exit 1; }
# a parent that is a file: the folder cannot be made
touch "$work/file"
rc=0
"$import" candump --config "$src/app/config/fs-car.toml" --out "$work/file/sub/drive" "$work/in.log" 2>"$work/bad.err" || rc=$?
if [ "$rc" -ne 1 ] || ! grep -q "velest-import: $work/file/sub: cannot create the output folder (" "$work/bad.err"; then
  echo "out_dir: --out under a file: exit $rc, expected 1 and the folder named:" >&2
  cat "$work/bad.err" >&2
  exit 1
fi
echo "out_dir: candump and export made their missing folders; under a file: $(cat "$work/bad.err")"
