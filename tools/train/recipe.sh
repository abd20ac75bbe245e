# The committed models' training recipe (tools/train/README.md, "The committed models"), on top of each
# run's --data, --val, --arch, --epochs and --out: sourced by tools/reproduce.sh, which trains them, and by
# tools/train/learning_curve.sh, which varies one option at a time (its options come after these and win).
# shellcheck shell=bash
# shellcheck disable=SC2034  # used by the scripts that source this file
recipe=(--activation tanh --batch 32 --lr 1e-3 --lr-schedule cosine --lr-min 1e-5 --loss output_rmse
        --clip 1 --dropout 0 --window 500 --stride 100 --warmup 200 --val-mode drives --patience 10 --seed 1)
