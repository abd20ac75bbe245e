#!/usr/bin/env python3
"""variance_probe.py: the offline probe of variance heads.

- On errors whose variance is a known function of the probe's inputs, a fitted head ranks them as that
  function does: the two-layer head finds a variance that grows with x0^2 (rank correlation of |error| with
  its std at least 0.85 of the true std's, the linear head's within 0.1 of none), and both find one that grows
  with x1 (0.95 of the true std's).
- The calibration factor undoes a known scale (a variance 4x too wide gets about 0.25), and the scores of
  a calibrated Gaussian are its coverage: 68 / 95 % within 1 / 2 std, 0.3 % beyond 3.
- End to end: a small mirror-trained network with a variance head over synthetic drives prints one row per
  head and set, and the file's own head scores its errors as calibrate.py's drive_errors makes them.
- A reserved held-out drive is refused for --train and --calibrate, naming it, and scored under --test.

  test_variance_probe.py      (exit 0: ok)
"""
from __future__ import annotations

import contextlib
import io
import pathlib
import sys
import tempfile

import numpy as np
import torch

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import calibrate  # noqa: E402
import export  # noqa: E402
import synth  # noqa: E402
import variance_probe as vp  # noqa: E402
import velest_formats as vf  # noqa: E402
from model import make_model  # noqa: E402


def main() -> int:
    failures = []
    torch.set_num_threads(1)

    def check(ok, what):
        if not ok:
            failures.append(what)

    rng = np.random.default_rng(5)
    n = 20000
    x = rng.normal(size=(n, 3))
    std = np.stack([np.exp(0.4 * x[:, 0] ** 2 - 0.5), np.exp(0.6 * x[:, 1])], axis=1)
    err = rng.normal(size=(n, 2)) * std
    xt = rng.normal(size=(n, 3))
    std_t = np.stack([np.exp(0.4 * xt[:, 0] ** 2 - 0.5), np.exp(0.6 * xt[:, 1])], axis=1)
    et = rng.normal(size=(n, 2)) * std_t
    oracle = [vp.spearman(np.abs(et[:, k]), std_t[:, k]) for k in range(2)]  # the true std's ranking
    lin = vp.fit_head(x, err, 0, epochs=40)
    mlp = vp.fit_head(x, err, 16, epochs=40)
    r_lin = [vp.spearman(np.abs(et[:, k]), lin(xt)[:, k]) for k in range(2)]
    r_mlp = [vp.spearman(np.abs(et[:, k]), mlp(xt)[:, k]) for k in range(2)]
    check(r_mlp[0] > 0.85 * oracle[0] and abs(r_lin[0]) < 0.1,
          f"variance in x0^2: rank correlation linear {r_lin[0]:.2f}, mlp {r_mlp[0]:.2f}, the true std {oracle[0]:.2f}")
    check(min(r_lin[1], r_mlp[1]) > 0.95 * oracle[1],
          f"variance in x1: rank correlation linear {r_lin[1]:.2f}, mlp {r_mlp[1]:.2f}, the true std {oracle[1]:.2f}")

    g = rng.normal(size=(n, 1))
    c = vp.calibration_factor(g[:, 0], np.full(n, 4.0))
    check(abs(c - 0.25) < 0.02, f"calibration factor of a 4x variance: {c:.3f}")
    (c1, c2, c3, _), = vp.scores(g, np.ones((n, 1)))
    check(abs(c1 - 68.3) < 1.5 and abs(c2 - 95.4) < 0.8 and c3 < 0.6,
          f"a Gaussian's scores: {c1:.1f} / {c2:.1f}, {c3:.2f}")

    torch.manual_seed(2)
    feats, outs = list(vf.PAPER_FEATURES), list(vf.resolve_outputs("all"))
    with tempfile.TemporaryDirectory() as tmp:
        d = pathlib.Path(tmp)
        with contextlib.redirect_stdout(io.StringIO()):
            synth.main([str(d / "drives"), "--drives", "3", "--seconds", "6", "--seed", "4"])
        files = sorted(str(p) for p in (d / "drives").glob("*.vfeat"))
        check(len(files) == 3, f"synthetic drives: {files}")
        model = make_model(len(feats), len(outs), [8], "tanh", 0.2, 0.0, variance=True)
        with torch.no_grad():
            model.var_head.weight.normal_(0, 0.3)
        model.mirror_trained = True
        export.export(model, feats, outs, 200.0, str(d / "m.vnn"))
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            rc = vp.main([str(d / "m.vnn"), "--train", files[0], "--calibrate", files[1], "--test", f"other={files[2]}",
                          "--hidden", "0,4", "--epochs", "2", "--every", "1"])
        rows = [line for line in out.getvalue().splitlines() if line.startswith("| ") and "---" not in line][1:]
        check(rc == 0 and len(rows) == 3 * 2, f"one row per head and set: {out.getvalue()}")
        spec = vf.read_weights(str(d / "m.vnn"))
        back = export.model_from_spec(spec)
        probe, e, v = vp.drive_probe(back, spec.inputs, spec.outputs, files[2])
        ce, cv, cs = calibrate.drive_errors(back, spec.inputs, files[2], spec.outputs, 200, "truth")
        io_ = [spec.outputs.index(o) for o in vp.OUTPUTS]
        check(np.allclose(e, ce[:, io_], atol=1e-6) and np.allclose(v, (cv + cs)[:, io_], rtol=1e-5),
              "the file's head: errors and variance as calibrate.drive_errors")
        check(probe.shape == (len(e), 2 * 8 + 4 + len(feats)), f"probe inputs: {probe.shape}")
        t = vf.read_feature_file(files[2])
        t.meta += "\nreserved=true\ndrive=held_out_one\n"
        vf.write_feature_file(str(d / "reserved.vfeat"), t)
        for role in ("--train", "--calibrate"):
            args = {"--train": files[0], "--calibrate": files[1]}
            args[role] = str(d / "reserved.vfeat")
            try:
                with contextlib.redirect_stdout(io.StringIO()):
                    vp.main([str(d / "m.vnn"), "--train", args["--train"], "--calibrate", args["--calibrate"],
                             "--hidden", "0", "--epochs", "1"])
                check(False, f"a reserved drive in {role} was used")
            except SystemExit as e:
                check("held_out_one is one of velest's reserved" in str(e), f"{role}: {e}")
        with contextlib.redirect_stdout(io.StringIO()):
            rc = vp.main([str(d / "m.vnn"), "--train", files[0], "--calibrate", files[1],
                          "--test", f"held-out={d / 'reserved.vfeat'}", "--hidden", "0", "--epochs", "1"])
        check(rc == 0, "a reserved drive is scored under --test")
    for f in failures:
        print("FAIL:", f)
    print("test_variance_probe:", "ok" if not failures else f"{len(failures)} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
