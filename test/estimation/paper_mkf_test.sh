#!/usr/bin/env bash
# [mkf] model = "paper" is the paper's filter bit for bit: velest-eval-run's estimates of the sample drive,
# baseline and reference mode, equal those the filter gave before the single-track model existed
# (test/data/sim/sample.paper_mkf.<mode>.csv: every 10th row, as printed). x86-64 host only (libm).
#   paper_mkf_test.sh VELEST_EVAL_RUN SOURCE_DIR WORK_DIR
set -euo pipefail
runner=$1 src=$2 work=$3
mkdir -p "$work"
for mode in baseline reference; do
  "$runner" --mode "$mode" --model paper --truth "$src/test/data/sim/sample.truth.csv" --out "$work/$mode.csv" \
    "$src/test/data/sim/sample.log" 2>/dev/null
  grep -v '^#' "$work/$mode.csv" | awk -F, 'NR==1 || (NR-2)%10==0 {print $1","$2","$3","$4","$5","$6}' >"$work/$mode.rows"
  if ! diff -q <(grep -v '^#' "$src/test/data/sim/sample.paper_mkf.$mode.csv") "$work/$mode.rows" >/dev/null; then
    echo "FAIL: the paper's MKF ($mode mode) changed; first differences:"
    diff <(grep -v '^#' "$src/test/data/sim/sample.paper_mkf.$mode.csv") "$work/$mode.rows" | head -6
    exit 1
  fi
  echo "paper MKF, $mode mode: $(($(wc -l <"$work/$mode.rows") - 1)) rows identical"
done
