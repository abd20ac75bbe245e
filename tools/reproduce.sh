#!/usr/bin/env bash
# Reproduces velest's trained models and the paper's accuracy table from scratch:
#   1. the standard dataset (velest-sim dataset, seed 1: 18 drives, 32 min);
#   2. the reference targets (reference-mode MKF + non-causal Gaussian smoothing);
#   3. one feature file per drive through the app's decode + zero-order hold (velest-features);
#   4. RNN-1 (GRU 64) and RNN-2 (GRU 32x2) (tools/train/train.py): the paper's recipe (input/output
#      normalisation, 500-step windows whose first 200 steps are outside the RMSE loss, Adam, gradient
#      clipping, 7.5% output dropout, early stopping on the validation split) with what measured better
#      here (tools/train/README.md): the mean of the five outputs' RMSEs as the loss, batch 32, Adam
#      from 1e-3 with a cosine decay over the epochs, validation on whole drives as the app runs them,
#      and a tanh candidate (leaky-ReLU was worse on validation with this recipe);
#   5. every test drive replayed through `velest replay` with each model, float and fixed point;
#   6. Table III against ground truth and the reference target, and the paper's figures.
#   tools/reproduce.sh [build-dir] [out-dir] [epochs]
# nn/models/rnn1.vnn and rnn2.vnn came from
#   tools/reproduce.sh build/release build/reproduce
# (15 epochs; RNN-1 best at epoch 8, RNN-2 at 15). Training took 3.3 min (RNN-1) + 4.1 min (RNN-2)
# of one core, the whole script 8.7 min wall (458 s CPU), on the shared 2-core machine under load.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/release}
out=${2:-build/reproduce}
epochs=${3:-15}
py=/usr/bin/python3
export OPENBLAS_NUM_THREADS=1 MALLOC_MMAP_THRESHOLD_=4294967296 MALLOC_TRIM_THRESHOLD_=4294967296
mkdir -p "$out"/{dataset,eval,features}

echo "reproduce: 1/6 dataset"
"$build/tools/sim/velest-sim" dataset --out "$out/dataset" --seed 1 | tail -n 1
echo "reproduce: 2/6 reference targets (all splits)"
"$py" tools/eval/velest_eval.py run --dataset "$out/dataset" --split all --out "$out/eval" \
  --runner "$build/tools/eval/velest-eval-run" >/dev/null
"$py" tools/eval/velest_eval.py targets --dataset "$out/dataset" --split all --out "$out/eval" >/dev/null
echo "reproduce: 3/6 features"
for log in "$out"/dataset/*.log; do
  d=$(basename "$log" .log)
  "$build/tools/features/velest-features" --log "$log" --truth "$out/dataset/$d.truth.csv" \
    --target "$out/eval/$d.target.csv" --out "$out/features/$d.vfeat" 2>/dev/null
done
recipe=(--activation tanh --batch 32 --lr 1e-3 --lr-schedule cosine --lr-min 1e-5 --loss output_rmse
        --clip 1 --dropout 0.075 --window 500 --stride 100 --warmup 200 --val-mode drives --patience 10 --seed 1)
for arch in rnn1 rnn2; do
  echo "reproduce: 4/6 training $arch ($epochs epochs at most, early stopping on validation)"
  "$py" tools/train/train.py --data "$out/features/train_*.vfeat" --val "$out/features/validation_*.vfeat" \
    --arch "$arch" "${recipe[@]}" --epochs "$epochs" --out "$out/$arch" --quiet | tee "$out/$arch.train.log" | tail -n 1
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
