#!/usr/bin/env bash
# velest's own held-out drives: 24 drives whose drive seeds, autocross track seeds and car set-ups no
# training, tuning or model selection uses (the standard dataset and tools/reproduce.sh derive their
# seeds with derive_seed(seed, 1000 + i) etc. from dataset seeds 1-9; these are plain seeds 9101-9124
# and track seeds 9201-9224, reserved with the benchmark's in tools/sim/include/velest/sim/reserved_seeds.hpp
# and read from `velest-sim reserved heldout`; velest-sim dataset, and velest-sim drive without --heldout,
# refuse them, and the drives' files say reserved = true, which tools/train refuses). Figures measured on
# them are given beside the test split's.
#
#   tools/eval/heldout.sh [build-dir] [out-dir]     -> out-dir/<drive>.{log,truth.csv,meta.toml}, manifest.csv
#
# The set: every surface (flat, gravel, bumpy, wet) at aggression 1.0, 1.1, 1.2 and 1.3, autocross
# layouts of 300-700 m, ambient 15-45 C, 90 s each, plus a skidpad and an acceleration run on gravel and
# wet; rare frame loss on the bus as in the dataset. The manifest has the dataset's columns, so
# velest_eval.py scores it with `--split heldout`.
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build/release}
out=${2:-build/heldout}
sim="$build/tools/sim/velest-sim"
mkdir -p "$out"
read -r seed0 track0 nseeds < <("$sim" reserved heldout)
surfaces=(flat gravel bumpy wet)
aggressions=(1.0 1.1 1.2 1.3)
temps=(15 25 35 45)
rows=()
drive() {  # name track surface aggression temp seed [extra args]
  local name=$1 track=$2 surface=$3 aggr=$4 temp=$5 seed=$6
  shift 6
  if [ "$seed" -ge $((seed0 + nseeds)) ]; then
    echo "heldout.sh: drive $name: seed $seed is past the reserved held-out seeds ($seed0 + $nseeds)" >&2
    exit 1
  fi
  "$sim" drive --out "$out/$name" --track "$track" --surface "$surface" --aggression "$aggr" --temp "$temp" \
    --seed "$seed" --fault frame_loss:all@0-end:0.0005 --heldout "$@" >/dev/null
  rows+=("$name,heldout,$surface,$track,$aggr,$temp,$seed")
}
i=0
for s in 0 1 2 3; do
  for a in 0 1 2 3; do
    length=$((300 + (i * 131) % 400))
    drive "heldout_autox_${surfaces[$s]}_a${aggressions[$a]}" autocross "${surfaces[$s]}" "${aggressions[$a]}" \
      "${temps[$(((s + a) % 4))]}" $((seed0 + i)) --track-seed $((track0 + i)) --length "$length" --duration 90
    i=$((i + 1))
  done
done
for s in 0 1 2 3; do  # a second layout per surface, at the highest aggression
  drive "heldout_autox2_${surfaces[$s]}" autocross "${surfaces[$s]}" 1.3 "${temps[$s]}" $((seed0 + i)) \
    --track-seed $((track0 + i)) --length $((450 + 60 * s)) --duration 90
  i=$((i + 1))
done
drive heldout_skidpad_gravel skidpad gravel 1.1 20 $((seed0 + i)) --duration 60; i=$((i + 1))
drive heldout_skidpad_wet skidpad wet 1.2 30 $((seed0 + i)) --duration 60; i=$((i + 1))
drive heldout_accel_wet acceleration wet 1.0 25 $((seed0 + i)); i=$((i + 1))
drive heldout_accel_gravel acceleration gravel 1.1 40 $((seed0 + i)); i=$((i + 1))
{
  echo "drive,split,surface,track,aggression,ambient_C,seed"
  printf '%s\n' "${rows[@]}"
} >"$out/manifest.csv"
echo "heldout: ${#rows[@]} drives in $out"
