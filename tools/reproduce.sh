#!/usr/bin/env bash
# Reproduces velest's trained models and the paper's accuracy table from scratch:
#   1. the standard dataset (velest-sim dataset, seed 1: 18 drives, 32 min);
#   2. the reference targets (reference-mode MKF + non-causal Gaussian smoothing);
#   3. one feature file per drive through the app's decode + zero-order hold (velest-features);
#   4. RNN-1 (GRU 64) and RNN-2 (GRU 32x2), leaky-ReLU candidate, the paper's recipe (tools/train/train.py);
#   5. every test drive replayed through `velest replay` with each model, float and fixed point;
#   6. Table III against ground truth and the reference target, and the paper's figures.
#   tools/reproduce.sh [build-dir] [out-dir] [epochs]
# With 25 epochs this takes about 30 min on one free core (leaky-ReLU RNN-1:
# ~12 s CPU per epoch); nn/models/rnn1.vnn came from
#   tools/reproduce.sh build/release build/reproduce 25
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/release}
out=${2:-build/reproduce}
epochs=${3:-80}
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
for arch in rnn1 rnn2; do
  echo "reproduce: 4/6 training $arch ($epochs epochs at most, early stopping on validation)"
  "$py" tools/train/train.py --data "$out/features/train_*.vfeat" --val "$out/features/validation_*.vfeat" \
    --arch "$arch" --activation leaky_relu --epochs "$epochs" --patience 15 --seed 1 --out "$out/$arch" --quiet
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
