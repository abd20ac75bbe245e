#!/usr/bin/env bash
# Reproduces velest's trained models and the paper's accuracy table from scratch:
#   1. the standard dataset (velest-sim dataset, seed 1: 18 drives, 32 min, the paper's Table I split), and
#      as more training data all drives of `velest-sim dataset` with the extra seeds (8 x 18 drives,
#      4 h 18 min; no autocross track and no drive seed repeats a seed-1 drive's; skidpad and
#      acceleration are the standard layouts in every seed), each with --fs-rules-layouts (half its
#      autocross drives on Formula Student rules layouts: hairpins, slaloms, slow technical sections)
#      and the even seeds with --randomise (every drive its own car and sensors, aggression 1.0-1.3):
#      how much the amount of data matters is tools/train/learning_curve.sh's table
#      (tools/train/README.md, "How much data"); and for RNN-1 the 180 drives of tools/train/hard_drives.sh
#      (4 h 30 min: hot cars, aggression 1.2-1.3, wet at the limit, randomised cars, some faults);
#   2. the reference targets (reference-mode MKF + non-causal Gaussian smoothing) of every drive;
#   3. one feature file per drive through the app's decode + zero-order hold + frozen-IMU substitution
#      (velest-features);
#   4. RNN-1 (GRU 64) and RNN-2 (GRU 32x2) (tools/train/train.py), side by side, one core each: the
#      paper's recipe (input/output normalisation, 500-step windows whose first 200 steps are outside the
#      RMSE loss, Adam, gradient clipping, early stopping on the validation split) with what measured
#      better here (tools/train/README.md): the mean of the five outputs' RMSEs as the loss, batch 32, Adam
#      from 1e-3 with a cosine decay over the epochs (RNN-1: batch 128 from 3e-3, 30 epochs, in the time
#      batch 32 takes for 16), validation on whole drives as the app runs them, no
#      output dropout (the paper's 7.5% was worse on validation with this much data) and a tanh candidate
#      (leaky-ReLU was worse on validation with this recipe);
#      validation = the standard dataset's 4 validation drives;
#   4b. each model's variance head (a Gaussian output head, weights format version 2): the GRU layers and
#      the mean head stay as trained in step 4, bit for bit (--freeze-mean), and a log-variance dense layer
#      over the same hidden state trains with the Gaussian negative log-likelihood (3 epochs), then its
#      variance is calibrated against ground truth (tools/train/calibrate.py, one factor per output) on
#      the 4 validation drives, 24 tuning drives (velest-sim drive, seeds 8001-8024, autocross at
#      aggression 1.0-1.3 on every surface: the validation drives alone, at 1.0-1.1, left the network's
#      vy overconfident on harder drives, and with 8 tuning drives it still was: 85 % within 2 std on
#      the test and held-out drives) and 16 tuning drives of randomised cars (tools/eval/randomised_tuning.sh,
#      seeds 8101-8117: with the car file's car alone the std was overconfident on cars unlike it, vx 47 %
#      and vy 58 % within 1 std on those 16; stop 30), then vx again on the car file's car alone (validation
#      and the 24): most of the randomised cars' extra vx error is their wheels' mean radius, which the app's
#      vx std carries as a term of its own (`[mkf] wheel_radius_prior_rel`; stop 31); with REPRODUCE_FROM_COMMITTED=1 step 4 starts from the committed
#      nn/models/rnn1.vnn and rnn2.vnn instead of training them (how the committed heads were made);
#   5. the standard dataset's test drives replayed through `velest replay` with each model, float and
#      fixed point;
#   6. Table III against ground truth and the reference target, and the paper's figures.
#   tools/reproduce.sh [build-dir] [out-dir] [epochs] [extra seeds, e.g. "2 3 4 5 6 7 8" or ""]
#      (epochs: both models' at most; "" or absent: each its own, RNN-1 30 and RNN-2 16)
# nn/models/rnn1.vnn and rnn2.vnn came from
#   tools/reproduce.sh build/release build/reproduce
# RNN-1 (stop 29): steps 1-4 and 4b for rnn1 alone (train.py with the options above and --augment-mirror 0.5
# on the 4 h 41 min of the plan plus the 4 h 30 min of tools/train/hard_drives.sh; 30 epochs at batch 128 from
# 3e-3, best validation at epoch 27, 50.8 min on one core beside other work; its variance head and calibration
# 2.5 min; stop 26's, batch 32 for 16 epochs: 52.4 min, its best validation 0.0312 against 0.0294). RNN-2 (stop 23's recipe, not
# retrained since: it trains without the hard drives and the mirror images, as above): steps 4 and 4b on the feature files of
# stop 22's run of steps 1-3, the same seeds and generator; 16 epochs, best validation at epoch 16, 64.2
# min side by side with stop 23's RNN-1 (46.9 min) on the shared 2-core machine (stop 22, with dropout
# and an idler machine: 39.2 and 52.7 min; the whole script 63 min). The variance heads: 3 epochs each,
# about 2 min side by side. Stop 27 ran the whole script at fae55fd: 64.5 min wall on the 2-core machine (RNN-1
# 52.7 min beside RNN-2's 43.2), 9.0 GB peak memory, both models bit for bit as committed. Stop 31 ran it at
# d5de525: 64.0 min wall, 9.0 GB peak; RNN-2's variance scales as committed (its file differs from byte 329,
# not looked into), RNN-1 not bit for bit: 6 of the 180 hard drives' reference targets moved by up to 0.012
# m/s with stop 30's wheel-radius learning, its training parted from epoch 2 (best validation 0.0296 at epoch
# 27 against the committed 0.0294; test RMSE vx 0.075, vy 0.050, as committed to 3 decimals).
# Stop 32 ran it at 89e19d2: 81.4 min wall beside builds and evaluations (RNN-1 68.9 min, RNN-2 64.0), 9.0 GB
# peak; RNN-1 came out as stop 31's run (best validation 0.0296 at epoch 27) and both models are now the committed
# ones, bit for bit (RNN-2's file differed from stop 23's because it was trained on stop 22's feature files).
# Stop 34 ran it with REPRODUCE_FROM_COMMITTED=1 at the mirror average's commit (RNN-1's weights file now says it
# was trained on mirror images, and calibrate.py fits it averaged with its mirror image): 19 min wall, both models
# bit for bit as committed.
# shellcheck disable=SC2034  # data_*, opts_*, mean_*: read through the namerefs of steps 4 and 4b
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/release}
out=${2:-build/reproduce}
epochs=${3:-}
extra_seeds=${4-2 3 4 5 6 7 8 9}
py=/usr/bin/python3
export OPENBLAS_NUM_THREADS=1 MALLOC_MMAP_THRESHOLD_=4294967296 MALLOC_TRIM_THRESHOLD_=4294967296
mkdir -p "$out"/{dataset,eval,features}

# One dataset: drives, reference targets, feature files (step 1-3).
prepare() {  # dataset-dir eval-dir features-dir seed [velest-sim dataset options]
  "$build/tools/sim/velest-sim" dataset --out "$1" --seed "$4" "${@:5}" | tail -n 1
  "$py" tools/eval/velest_eval.py run --dataset "$1" --split all --out "$2" \
    --runner "$build/tools/eval/velest-eval-run" >/dev/null
  "$py" tools/eval/velest_eval.py targets --dataset "$1" --split all --out "$2" >/dev/null
  mkdir -p "$3"
  for log in "$1"/*.log; do
    d=$(basename "$log" .log)
    "$build/tools/features/velest-features" --log "$log" --truth "$1/$d.truth.csv" \
      --target "$2/$d.target.csv" --out "$3/$d.vfeat" 2>/dev/null
  done
}
echo "reproduce: 1-3/6 the standard dataset (seed 1): drives, reference targets, features"
prepare "$out/dataset" "$out/eval" "$out/features" 1
data=(--data "$out/features/train_*.vfeat")
for seed in $extra_seeds; do
  # every extra seed: half its autocross drives on Formula Student rules layouts; even seeds: randomised cars
  options=(--fs-rules-layouts)
  if [ $((seed % 2)) = 0 ]; then options+=(--randomise); fi
  echo "reproduce: 1-3/6 more training drives (seed $seed, ${options[*]}): drives, reference targets, features"
  x="$out/more/seed$seed"
  prepare "$x/dataset" "$x/eval" "$x/features" "$seed" "${options[@]}"
  rm -f "$x"/dataset/*.log "$x"/eval/*.csv  # only the feature files are needed from here on
  data+=(--data "$x/features/*.vfeat")
done
# RNN-1 also trains on 4 h 30 min of the conditions the plan has least of: hot cars, aggression 1.2-1.3, wet at
# the limit, randomised cars, a quarter with a sensor fault (tools/train/hard_drives.sh, plain seeds 8201-8380)
echo "reproduce: 1-3/6 the hard-conditions drives for RNN-1 (tools/train/hard_drives.sh)"
tools/train/hard_drives.sh "$build" "$out/hard" 180 | tail -n 1
data_rnn1=("${data[@]}" --data "$out/hard/features/*.vfeat")  # each architecture's --data options
data_rnn2=("${data[@]}")
# and its options on top of the recipe: RNN-1 (stop 26) also trains on the windows' left-right mirror images
# (train.py --augment-mirror, its variance head too); the committed RNN-2 (stop 23) had none
opts_rnn1=(--augment-mirror 0.5)
opts_rnn2=()
# and for the mean model's training only (step 4; not the variance head's): RNN-1 (stop 29) at 4x the batch and
# 3x the learning rate, whose epochs take 0.58 of the time, for 30 epochs (tools/train/README.md, "Epochs")
mean_rnn1=(--batch 128 --lr 3e-3 --epochs "${epochs:-30}")
mean_rnn2=(--epochs "${epochs:-16}")
. tools/train/recipe.sh  # recipe=(...), the options of step 4
if [ "${REPRODUCE_FROM_COMMITTED:-0}" = 1 ]; then
  echo "reproduce: 4/6 skipped: starting from the committed nn/models/rnn1.vnn and rnn2.vnn"
  # their GRU layers and mean head, without the variance head: what step 4 writes
  for arch in rnn1 rnn2; do
    mkdir -p "$out/$arch"
    "$py" -c 'import sys; sys.path.insert(0, "tools/train"); import velest_formats as vf
s = vf.read_weights(sys.argv[1]); s.var_w = s.var_b = s.var_scale = None; vf.write_weights(sys.argv[2], s)' \
      "nn/models/$arch.vnn" "$out/$arch/mean.vnn"
  done
else
  echo "reproduce: 4/6 training rnn1 and rnn2 side by side (${epochs:-30 and 16} epochs at most, early stopping on validation;" \
    "progress in $out/rnn1.train.log, $out/rnn2.train.log)"
  pids=()
  for arch in rnn1 rnn2; do
    declare -n arch_data="data_$arch" arch_opts="opts_$arch" arch_mean="mean_$arch"
    "$py" tools/train/train.py "${arch_data[@]}" --val "$out/features/validation_*.vfeat" \
      --arch "$arch" "${recipe[@]}" ${arch_opts[@]+"${arch_opts[@]}"} "${arch_mean[@]}" --out "$out/$arch.mean" --quiet \
      >"$out/$arch.train.log" 2>&1 &
    pids+=($!)
  done
  for i in 0 1; do
    wait "${pids[$i]}" || { echo "reproduce: training failed, see $out/rnn$((i + 1)).train.log" >&2; exit 1; }
  done
  tail -q -n 1 "$out/rnn1.train.log" "$out/rnn2.train.log"
  for arch in rnn1 rnn2; do mkdir -p "$out/$arch" && cp "$out/$arch.mean/model.vnn" "$out/$arch/mean.vnn"; done
fi
echo "reproduce: 4b/6 variance heads (GRU and mean head fixed; Gaussian NLL; calibrated on validation + tuning drives)"
tune="$out/tuning"
mkdir -p "$tune"
# 24 drives in three blocks of 8 (tools/eval/tuning_plan.sh)
. tools/eval/tuning_plan.sh
for i in $(seq 0 23); do
  s=$((8001 + i))
  "$build/tools/sim/velest-sim" drive --out "$tune/t$s" --track autocross --track-seed "$s" \
    --surface "$(tuning_surface "$i")" --duration 80 --aggression "$(tuning_aggression "$i")" --seed "$s" \
    --fault frame_loss:all@0-end:0.0005 >/dev/null
  "$build/tools/features/velest-features" --log "$tune/t$s.log" --truth "$tune/t$s.truth.csv" --out "$tune/t$s.vfeat" \
    2>/dev/null
done
# and 16 randomised cars (tools/eval/randomised_tuning.sh)
tune_random="$out/tuning_random"
tools/eval/randomised_tuning.sh "$build" "$tune_random" >/dev/null
for log in "$tune_random"/*.log; do
  "$build/tools/features/velest-features" --log "$log" --truth "${log%.log}.truth.csv" --out "${log%.log}.vfeat" 2>/dev/null
done
variance=(--loss nll --freeze-mean --batch 32 --lr 3e-3 --lr-schedule cosine --lr-min 1e-5 --clip 1 --dropout 0
          --window 500 --stride 100 --warmup 200 --val-mode drives --epochs 3 --patience 3 --seed 1)
for arch in rnn1 rnn2; do
  declare -n arch_data="data_$arch" arch_opts="opts_$arch"
  "$py" tools/train/train.py "${arch_data[@]}" --val "$out/features/validation_*.vfeat" --init "$out/$arch/mean.vnn" \
    "${variance[@]}" ${arch_opts[@]+"${arch_opts[@]}"} --out "$out/$arch.var" --quiet >"$out/$arch.variance.log" 2>&1 ||
    { echo "reproduce: variance head failed, see $out/$arch.variance.log" >&2; exit 1; }
  "$py" tools/train/calibrate.py "$out/$arch.var/model.vnn" "$out/features/validation_*.vfeat" "$tune/*.vfeat" \
    "$tune_random/*.vfeat" --out "$out/$arch.var/all_cars.vnn"
  # vx again on the car file's car alone: the randomised cars' extra vx error is their wheels' mean radius,
  # which the app's std carries as its own term (estimation/include/velest/estimation/wheel_radius.hpp)
  "$py" tools/train/calibrate.py "$out/$arch.var/all_cars.vnn" "$out/features/validation_*.vfeat" "$tune/*.vfeat" \
    --outputs vx --out "$out/$arch/model.vnn"
done
echo "reproduce: 5/6 velest replay of the test drives"
extra=()
for arch in rnn1 rnn2; do
  for prec in float fixed; do
    name="${arch}_${prec}"
    extra+=(--estimator "$name=$name")
    for log in "$out"/dataset/test_*.log; do
      d=$(basename "$log" .log)
      t0=$(sed -n 's/^# t0_unix_s: *//p' "$out/dataset/$d.truth.csv")
      "$build/app/velest" replay "$log" --t0 "$t0" --weights "$out/$arch/model.vnn" --precision "$prec" \
        --output gru --quiet --out "$out/eval/$d.$name.csv"
    done
  done
done
echo "reproduce: 6/6 table and plots"
"$py" tools/eval/velest_eval.py table --dataset "$out/dataset" --split test --out "$out/eval" "${extra[@]}" >/dev/null
"$py" tools/eval/velest_eval.py plots --dataset "$out/dataset" --split test --out "$out/eval" "${extra[@]}" >/dev/null
cat "$out/eval/table.md"
echo "reproduce: models in $out/rnn1/model.vnn and $out/rnn2/model.vnn (commit them as nn/models/rnn1.vnn, rnn2.vnn)"
