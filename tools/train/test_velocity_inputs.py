#!/usr/bin/env python3
"""A network on velocity sensors: train.py accepts a feature list with the
optical and GNSS signals (here the paper's 13 plus gnss_vx, gnss_vy: 15, more
than the 13-input networks take), the weights file names them, and velest
replay loads it (the app's wider network) and runs it on the sample drive,
whose GNSS frames feed those inputs.

  test_velocity_inputs.py <velest> <source-dir>      (exit 0: ok)
"""
from __future__ import annotations

import contextlib
import io
import pathlib
import re
import subprocess
import sys
import tempfile

import torch

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import synth  # noqa: E402
import train  # noqa: E402
import velest_formats as vf  # noqa: E402

FEATURES = vf.PAPER_FEATURES + ["gnss_vx", "gnss_vy"]


def main() -> int:
    velest, src = sys.argv[1], pathlib.Path(sys.argv[2])
    torch.set_num_threads(1)
    failures = []
    with tempfile.TemporaryDirectory() as d:
        tmp = pathlib.Path(d)
        synth.main([str(tmp / "data"), "--drives", "2", "--seconds", "12", "--seed", "5"])
        t = vf.read_feature_file(next((tmp / "data").glob("*.vfeat")))
        for name in ("optical_vx", "optical_vy", "gnss_vx", "gnss_vy"):
            if name not in t.columns:
                failures.append(f"synth.py wrote no {name} column")
        args = ["--data", str(tmp / "data" / "*.vfeat"), "--features", ",".join(FEATURES), "--outputs", "vx,vy",
                "--target", "truth", "--window", "200", "--stride", "100", "--warmup", "50", "--batch", "16",
                "--quiet", "--arch", "16", "--epochs", "2", "--out", str(tmp / "run")]
        with contextlib.redirect_stdout(io.StringIO()):
            train.train(train.parse_args(args))
        model = tmp / "run" / "model.vnn"
        spec = vf.read_weights(model)
        if list(spec.inputs) != FEATURES:
            failures.append(f"the weights file's inputs are {spec.inputs}, not {FEATURES}")
        r = subprocess.run([velest, "replay", str(src / "test/data/sim/sample.log"), "--weights", str(model),
                            "--output", "gru", "--out", str(tmp / "e.csv")], capture_output=True, text=True)
        m = re.search(r"GRU steps (\d+)", r.stderr)
        steps = int(m.group(1)) if m else -1
        if r.returncode != 0 or steps < 4000:
            failures.append(f"velest replay with the 15-input model: exit {r.returncode}, GRU steps {steps}:\n"
                            + r.stderr[-800:])
        print(f"test_velocity_inputs: {len(spec.inputs)} inputs ({', '.join(FEATURES[-2:])} among them), "
              f"velest replay ran {steps} GRU steps on the sample drive")
    for f in failures:
        print("test_velocity_inputs: FAIL: " + f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
