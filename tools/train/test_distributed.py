#!/usr/bin/env python3
"""train.py under torchrun with 2 local processes (DistributedDataParallel, gloo on the CPU) follows the
one-process run at the same global batch: every epoch's training and validation loss within a relative
1e-5 (measured: 1e-8), for the per-output loss with frozen-sensor augmentation and a last batch that
splits unevenly. A one-process run at half the batch (what each process sees) differs by far more, so the
comparison can fail.

  test_distributed.py        (exit 0: ok; about 40 s on 2 cores)
"""
from __future__ import annotations

import csv
import os
import pathlib
import subprocess
import sys
import tempfile

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import synth  # noqa: E402
import velest_formats as vf  # noqa: E402

TOLERANCE = 1e-5  # relative, per epoch, training and validation loss
ENV = dict(os.environ, MALLOC_MMAP_THRESHOLD_="4294967296", MALLOC_TRIM_THRESHOLD_="4294967296",
           OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", VELEST_NO_REEXEC="1")


def history(out):
    with open(out / "history.csv") as f:
        return [(float(r["train_loss"]), float(r["val_loss"])) for r in csv.DictReader(f)]


def run(cmd, what):
    r = subprocess.run(cmd, env=ENV, capture_output=True, text=True, timeout=300)
    if r.returncode != 0:
        print(f"test_distributed: {what} failed ({r.returncode}):\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}")
        sys.exit(1)
    return r.stdout + r.stderr


def main() -> int:
    failures = []
    with tempfile.TemporaryDirectory() as d:
        tmp = pathlib.Path(d)
        synth.main([str(tmp / "data"), "--drives", "3", "--seconds", "12", "--seed", "3"])
        common = ["--data", str(tmp / "data" / "*.vfeat"), "--window", "200", "--stride", "50", "--warmup", "50",
                  "--quiet", "--arch", "16", "--epochs", "4", "--patience", "100", "--dropout", "0",
                  "--loss", "output_rmse", "--augment-freeze", "0.5", "--lr", "2e-3"]
        train = [sys.executable, str(HERE / "train.py")]
        run(train + common + ["--batch", "16", "--out", str(tmp / "one")], "one process")
        run(train + common + ["--batch", "8", "--out", str(tmp / "half")], "one process, half the batch")
        # torchrun; --redirects/--tee 1: Debian's torch 1.13 on Python 3.11 cannot parse their default "0"
        text = run([sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc_per_node", "2",
                    "--redirects", "1", "--tee", "1", "--log_dir", str(tmp / "logs"), str(HERE / "train.py")] +
                   common + ["--batch", "16", "--out", str(tmp / "two")], "torchrun, 2 processes")
        if "2 processes (gloo), global batch 16" not in text:
            failures.append("rank 0 does not say it trains with 2 gloo processes:\n" + text[-1500:])
        one, two, half = history(tmp / "one"), history(tmp / "two"), history(tmp / "half")
        worst = 0.0
        for e, (a, b) in enumerate(zip(one, two), 1):
            for k, name in enumerate(("train", "val")):
                rel = abs(a[k] - b[k]) / abs(a[k])
                worst = max(worst, rel)
                if rel > TOLERANCE:
                    failures.append(f"epoch {e} {name} loss: 1 process {a[k]:.8f}, 2 processes {b[k]:.8f}")
        if len(one) != len(two):
            failures.append(f"{len(one)} epochs in one process, {len(two)} in two")
        control = max(abs(a[0] - c[0]) / abs(a[0]) for a, c in zip(one, half))
        if control < 100 * TOLERANCE:
            failures.append(f"half the batch is within {control:.2e} of the full batch: the comparison cannot fail")
        w1, w2 = vf.read_weights(tmp / "one" / "model.vnn"), vf.read_weights(tmp / "two" / "model.vnn")
        if list(w1.hidden) != list(w2.hidden):
            failures.append("rank 0's exported model has another shape")
        print(f"test_distributed: {len(one)} epochs, largest relative difference 1 vs 2 processes {worst:.2e} "
              f"(tolerance {TOLERANCE:g}); half the batch: {control:.2e}")
    for f in failures:
        print("test_distributed: FAIL: " + f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
