#!/usr/bin/env python3
"""train.py --max-minutes: a run of 1,000 epochs with a limit of a few seconds
stops between epochs, says so, and exports the best epoch so far (model.vnn);
no epoch ends far past the limit.

  test_max_minutes.py        (exit 0: ok)
"""
from __future__ import annotations

import contextlib
import io
import pathlib
import sys
import tempfile
import time

import torch

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import synth  # noqa: E402
import train  # noqa: E402
import velest_formats as vf  # noqa: E402


def main() -> int:
    torch.set_num_threads(1)
    with tempfile.TemporaryDirectory() as d:
        tmp = pathlib.Path(d)
        synth.main([str(tmp / "data"), "--drives", "2", "--seconds", "12", "--seed", "3"])
        limit_min = 0.08  # 4.8 s
        args = ["--data", str(tmp / "data" / "*.vfeat"), "--window", "200", "--stride", "100", "--warmup", "50",
                "--batch", "16", "--quiet", "--arch", "16", "--epochs", "1000", "--patience", "1000",
                "--max-minutes", str(limit_min), "--out", str(tmp / "run")]
        out = io.StringIO()
        t0 = time.monotonic()
        with contextlib.redirect_stdout(out):
            r = train.train(train.parse_args(args))
        wall = time.monotonic() - t0
        text = out.getvalue()
        failures = []
        epochs = len(r["history"])
        longest = max(h[3] for h in r["history"])
        if not 1 <= epochs < 1000:
            failures.append(f"{epochs} epochs ran under a {limit_min} min limit")
        if "train: wall-time limit: --max-minutes 0.08 reached after epoch" not in text:
            failures.append("no line says the limit stopped the training:\n" + text[-600:])
        # the training loop (not the set-up or the export) ends within one epoch of the limit
        trained = sum(h[3] for h in r["history"])
        if trained > 60 * limit_min + 2 * longest + 1.0:
            failures.append(f"epochs took {trained:.1f} s for a {60 * limit_min:.1f} s limit")
        model = tmp / "run" / "model.vnn"
        if not model.exists():
            failures.append("no model.vnn exported")
        else:
            spec = vf.read_weights(model)
            if list(spec.hidden) != [16]:
                failures.append(f"exported model has hidden {spec.hidden}")
        print(f"test_max_minutes: {epochs} epochs in {wall:.1f} s (training {trained:.1f} s, longest epoch "
              f"{longest:.2f} s) under a {60 * limit_min:.1f} s limit; best epoch {r['best_epoch']}")
        for f in failures:
            print("test_max_minutes: FAIL: " + f)
        return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
