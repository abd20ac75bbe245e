#!/usr/bin/env bash
# velest-tyre-fit recovers the simulator's tyre from a drive with ground truth, starting from a wrong car
# file, and finds a gravel drive's lower grip on a drive it did not fit.
#   tyre_fit_test.sh VELEST_SIM VELEST_FEATURES VELEST_TYRE_FIT SOURCE_DIR WORK_DIR
set -euo pipefail
sim=$1 features=$2 fit=$3 src=$4 work=$5
mkdir -p "$work"
# The car file with a wrong tyre: lateral B 9 and D 1.2 (the simulator's car: 12.56, 1.60).
sed -e '/^\[tyre\]/,$ s/^mf_b = .*/mf_b = 9.0/' -e '/^\[tyre\]/,$ s/^mf_d = .*/mf_d = 1.2/' \
  -e 's#^weights = .*#weights = ""#' "$src/app/config/fs-car.toml" >"$work/wrong.toml"
"$features" --log "$src/test/data/sim/sample.log" --truth "$src/test/data/sim/sample.truth.csv" \
  --out "$work/sample.vfeat" 2>/dev/null
"$sim" drive --out "$work/gravel" --track autocross --surface gravel --duration 40 --seed 31 --track-seed 31 >/dev/null
"$features" --log "$work/gravel.log" --truth "$work/gravel.truth.csv" --out "$work/gravel.vfeat" 2>/dev/null
"$fit" --config "$work/wrong.toml" --fit "$work/sample.vfeat" --check "$work/gravel.vfeat" --out "$work/tyre.toml" \
  | tee "$work/fit.txt"
value() { sed -n "s/^$1 = //p" "$work/tyre.toml"; }
check() {  # name value lo hi
  if ! awk -v v="$2" -v lo="$3" -v hi="$4" 'BEGIN { exit !(v >= lo && v <= hi) }'; then
    echo "FAIL: $1 = $2, expected within [$3, $4]"
    exit 1
  fi
  echo "ok: $1 = $2 within [$3, $4]"
}
check "lateral B" "$(value mf_b)" 11.3 13.8     # the simulator's 12.56 +- 10 %
check "lateral D" "$(value mf_d)" 1.52 1.68     # 1.60 +- 5 %
gravel_grip=$(sed -n 's/^ *grip \([0-9.]*\) .*gravel.vfeat$/\1/p' "$work/fit.txt" | tail -n 1)
# gravel: D x 0.62 and B x 0.65 in the simulator, stiffness x 0.40 = g^1.5 for g = 0.54
check "gravel grip (check drive)" "$gravel_grip" 0.45 0.70
# on the check drive the fitted tyre explains the lateral force better than the wrong one
wrong=$(sed -n '/^check drives/,$ s/^ *car file *lateral force *\([0-9.]*\) N.*/\1/p' "$work/fit.txt")
fitted=$(sed -n '/^check drives/,$ s/^ *fitted *lateral force *\([0-9.]*\) N.*/\1/p' "$work/fit.txt")
check "check-drive force residual, fitted / wrong" "$(awk -v a="$fitted" -v b="$wrong" 'BEGIN { print a / b }')" 0 0.9
