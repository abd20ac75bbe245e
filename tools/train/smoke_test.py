#!/usr/bin/python3
"""Training smoke test (ctest test_nn_train_smoke): the whole pipeline on a
small synthetic set, in about a minute on the CPU.

1. The Python side's signal names (parsed from features.hpp) equal what the C++
   side prints (`velest-nn names`).
2. train.py trains RNN-1 (leaky-ReLU) and RNN-2 (tanh) a few epochs: the
   training loss falls, checkpoints and the weights file appear.
3. The C++ loader loads the exported file (`velest-nn info`) and runs it over a
   whole drive (`velest-nn run`): float within 1e-4 of PyTorch (float32 on
   both sides, thousands of steps), fixed point within 2% of the outputs' std.
4. A reduced model (steering + wheel speeds -> vy at 100 Hz) trains and runs.
5. The same seed reproduces the same losses.
6. --loss beta_nll from a trained model (--init): the file gains a calibrated
   variance head, and the C++ network's predicted std equals PyTorch's (float
   to 1e-4 relative, fixed point to 5%); calibrate.py --outputs refits only the
   outputs named.

    /usr/bin/python3 tools/train/smoke_test.py PATH/TO/velest-nn
"""

from __future__ import annotations

import os
import pathlib
import subprocess
import sys
import tempfile

import numpy as np
import torch

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import synth  # noqa: E402
import train  # noqa: E402
import velest_formats as vf  # noqa: E402

failures = []


def check(ok: bool, what: str) -> None:
    print(("ok   " if ok else "FAIL ") + what, flush=True)
    if not ok:
        failures.append(what)


def run_cpp(tool, *args) -> str:
    r = subprocess.run([tool, *args], capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"{tool} {' '.join(args)}: exit {r.returncode}: {r.stderr}")
    return r.stdout


def compare_with_cpp(tool, tmp, model_path, result, drive, label, features):
    table = vf.read_feature_file(drive)
    x = np.stack([table.column(f) for f in features], axis=1)
    model = result["model"]
    with torch.no_grad():
        y_py, var_py = model.forward_dist(torch.from_numpy(x)[None].float())
        y_py = y_py[0].numpy()
    n_out = y_py.shape[1]
    info = run_cpp(tool, "info", str(model_path))
    check(model.activation in info, f"{label}: velest-nn info reads the weights file: {info.splitlines()[0]}")
    for fixed in (False, True):
        out = tmp / f"{label}_{'fixed' if fixed else 'float'}.vfeat"
        run_cpp(tool, "run", str(model_path), str(drive), str(out), *(["--fixed"] if fixed else []))
        table_cpp = vf.read_feature_file(out)
        y_cpp = table_cpp.data[:, :n_out]
        err = np.abs(y_cpp - y_py).max(axis=0)
        if var_py is not None:
            std_py = np.sqrt(var_py[0].numpy())
            check(table_cpp.columns[n_out:] == ["std." + c for c in table_cpp.columns[:n_out]],
                  f"{label}: velest-nn run writes std.<output> columns")
            rel = np.abs(table_cpp.data[:, n_out:] / std_py - 1).max()
            tol = 0.05 if fixed else 1e-4
            check(rel < tol, f"{label}: {'fixed' if fixed else 'float'} std vs PyTorch: max relative {rel:.3g}")
        if fixed:
            norm = err / model.out_std.numpy()
            check(norm.max() < 0.02, f"{label}: fixed point vs PyTorch over {len(x)} steps: max {norm.max():.3g} std")
        else:
            check(err.max() < 1e-4, f"{label}: C++ float vs PyTorch over {len(x)} steps: max |error| {err.max():.3g}")
            # Rows with a non-finite input are refused as the app refuses them: none before the first step
            # the network takes (NaN estimate and std), the last row's again after it.
            holes = vf.read_feature_file(drive)
            c = holes.columns.index(features[0])
            holes.data[:3, c] = np.nan
            holes.data[10, c] = np.inf
            vf.write_feature_file(tmp / f"{label}_holes.vfeat", holes)
            out_h = tmp / f"{label}_holes_out.vfeat"
            run_cpp(tool, "run", str(model_path), str(tmp / f"{label}_holes.vfeat"), str(out_h))
            h = vf.read_feature_file(out_h).data
            check(np.isnan(h[:3]).all() and np.isfinite(h[3:]).all() and np.array_equal(h[10], h[9]),
                  f"{label}: velest-nn run refuses non-finite rows: NaN before its first step, the last row after")


def main() -> int:
    tool = sys.argv[1]
    torch.set_num_threads(1)
    names = run_cpp(tool, "names").split("\n")
    cpp_signals = [l.split()[1] for l in names if l.startswith("signal ")]
    cpp_outputs = [l.split()[1] for l in names if l.startswith("output ")]
    cpp_paper = [l.split()[1] for l in names if l.startswith("paper ")]
    check(cpp_signals == vf.SIGNALS and cpp_outputs == vf.OUTPUTS and cpp_paper == vf.PAPER_FEATURES,
          "Python's signal tables (parsed from features.hpp) equal the C++ ones")
    check(set(l.split()[2] for l in names if l.startswith("signal ")) and
          all(vf.SIGNAL_UNITS[l.split()[1]] == " ".join(l.split()[2:]) for l in names if l.startswith("signal ")),
          "units agree")

    with tempfile.TemporaryDirectory() as d:
        tmp = pathlib.Path(d)
        synth.main([str(tmp / "data"), "--drives", "3", "--seconds", "24", "--seed", "5"])
        common = ["--data", str(tmp / "data" / "*.vfeat"), "--window", "300", "--stride", "100", "--warmup", "100",
                  "--batch", "16", "--quiet", "--patience", "100", "--lr", "3e-3"]
        r1 = train.train(train.parse_args(common + ["--arch", "rnn1", "--activation", "leaky_relu", "--epochs", "6",
                                                    "--out", str(tmp / "rnn1")]))
        losses = [h[1] for h in r1["history"]]
        check(losses[-1] < 0.8 * losses[0], f"rnn1 leaky: training loss falls {losses[0]:.3f} -> {losses[-1]:.3f}")
        for f in ("model.vnn", "best.pt", "last.pt", "history.csv"):
            check((tmp / "rnn1" / f).exists(), f"rnn1: wrote {f}")
        drive = tmp / "data" / "synth_02.vfeat"
        compare_with_cpp(tool, tmp, tmp / "rnn1" / "model.vnn", r1, drive, "rnn1", vf.PAPER_FEATURES)

        r2 = train.train(train.parse_args(common + ["--arch", "rnn2", "--activation", "tanh", "--epochs", "4",
                                                    "--out", str(tmp / "rnn2")]))
        l2 = [h[1] for h in r2["history"]]
        check(l2[-1] < l2[0], f"rnn2 tanh: training loss falls {l2[0]:.3f} -> {l2[-1]:.3f}")
        compare_with_cpp(tool, tmp, tmp / "rnn2" / "model.vnn", r2, drive, "rnn2", vf.PAPER_FEATURES)

        # A team without torques or IMUs, logging at 100 Hz, with a reference for vy only.
        synth.main([str(tmp / "d100"), "--drives", "2", "--seconds", "30", "--rate", "100", "--seed", "6"])
        feats = "steering_angle,wheel_speed_fl,wheel_speed_fr,wheel_speed_rl,wheel_speed_rr"
        r3 = train.train(train.parse_args(["--data", str(tmp / "d100" / "*.vfeat"), "--window", "200", "--stride",
                                           "50", "--warmup", "50", "--batch", "16", "--quiet", "--arch", "48",
                                           "--activation", "tanh", "--features", feats, "--outputs", "vy",
                                           "--target", "truth", "--epochs", "2", "--out", str(tmp / "red")]))
        info = run_cpp(tool, "info", str(tmp / "red" / "model.vnn"))
        check("GRU(5->48)+Dense(48->1)" in info and "100" in info and "outputs: vy" in info,
              f"reduced model records features, outputs and rate: {' / '.join(info.splitlines())}")
        compare_with_cpp(tool, tmp, tmp / "red" / "model.vnn", r3, tmp / "d100" / "synth_01.vfeat", "reduced",
                         feats.split(","))

        r4 = train.train(train.parse_args(common + ["--init", str(tmp / "rnn1" / "model.vnn"), "--loss", "beta_nll",
                                                    "--epochs", "3", "--out", str(tmp / "var")]))
        l4 = [h[1] for h in r4["history"]]
        check(l4[-1] < l4[0], f"rnn1 beta_nll from rnn1: training loss falls {l4[0]:.3f} -> {l4[-1]:.3f}")
        spec4 = vf.read_weights(tmp / "var" / "model.vnn")
        check(spec4.var_w is not None and spec4.version == 2 and (spec4.var_scale != 1).any() and
              (spec4.input_min < spec4.input_max).all(),
              f"beta_nll: the file has a calibrated variance head (scale {spec4.var_scale}) and input ranges")
        info4 = run_cpp(tool, "info", str(tmp / "var" / "model.vnn"))
        check("+Variance(64->5)" in info4, f"velest-nn info sees the variance head: {info4.splitlines()[0]}")
        compare_with_cpp(tool, tmp, tmp / "var" / "model.vnn", r4, drive, "rnn1_var", vf.PAPER_FEATURES)
        # calibrate.py --outputs: only the outputs named are fitted, the others keep the file's scale
        import calibrate
        calibrate.main([str(tmp / "var" / "model.vnn"), str(tmp / "data" / "synth_0*.vfeat"), "--outputs", "vy",
                        "--out", str(tmp / "var" / "vy_only.vnn")])
        calibrate.main([str(tmp / "var" / "model.vnn"), str(tmp / "data" / "synth_0*.vfeat"),
                        "--out", str(tmp / "var" / "all.vnn")])
        spec5 = vf.read_weights(tmp / "var" / "vy_only.vnn")
        spec6 = vf.read_weights(tmp / "var" / "all.vnn")
        vy = spec4.outputs.index("vy")
        others = [k for k in range(len(spec4.outputs)) if k != vy]
        check(spec5.var_scale[vy] == spec6.var_scale[vy] and
              (spec5.var_scale[others] == spec4.var_scale[others]).all() and
              (spec6.var_scale[others] != spec4.var_scale[others]).any(),
              f"calibrate --outputs vy: vy's scale as a fit of all ({spec5.var_scale[vy]:.4g}), the others "
              f"unchanged ({spec5.var_scale[others]}; a fit of all: {spec6.var_scale[others]})")
        try:
            calibrate.main([str(tmp / "var" / "model.vnn"), str(tmp / "data" / "synth_0*.vfeat"), "--outputs", "beta"])
            check(False, "calibrate --outputs beta is refused")
        except SystemExit as e:
            check("not among" in str(e), f"calibrate --outputs beta is refused: {e}")

        # --augment-mirror: the file says so, and calibrate.py fits the mean of the network and its mirror image
        # (the app's gru_mirror_average) with the spread of the two as a variance term of its own
        check(not spec4.mirror_trained, "a model trained without mirror images is not flagged")
        train.train(train.parse_args(common + ["--init", str(tmp / "rnn1" / "model.vnn"), "--loss", "nll",
                                               "--freeze-mean", "--augment-mirror", "0.5", "--epochs", "2",
                                               "--out", str(tmp / "mirror")]))
        spec7 = vf.read_weights(tmp / "mirror" / "model.vnn")
        check(spec7.mirror_trained, "--augment-mirror: the weights file carries the mirror flag")
        info7 = run_cpp(tool, "info", str(tmp / "mirror" / "model.vnn"))
        check("trained on mirror images" in info7, f"velest-nn info sees the mirror flag: {info7.splitlines()[0]}")
        from export import model_from_spec
        m7 = model_from_spec(spec7)
        e7, v7, sp7 = calibrate.drive_errors(m7, spec7.inputs, drive, spec7.outputs, 100, "truth")
        spec7.mirror_trained = False
        e8, v8, sp8 = calibrate.drive_errors(model_from_spec(spec7), spec7.inputs, drive, spec7.outputs, 100, "truth")
        check(sp7 is not None and sp8 is None and (sp7 >= 0).all() and sp7.max() > 0 and not np.array_equal(e7, e8),
              "calibrate.py runs a flagged model as the mean of it and its mirror image, with their spread")
        check(not np.array_equal(v7, v8), "the flagged model's head variance is the mean of the two heads'")
        # velest-nn run: the flagged model as the app runs it (the mirror average), --once the network alone
        t7 = vf.read_feature_file(drive)
        x7 = np.stack([t7.column(f) for f in spec7.inputs], axis=1).astype(np.float32)
        pi, si = vf.mirror_map(list(spec7.inputs))
        po, so = vf.mirror_map(list(spec7.outputs))
        with torch.no_grad():
            a7, va7 = (v[0].numpy() for v in m7.forward_dist(torch.from_numpy(x7)[None]))
            b7, vb7 = (v[0].numpy() for v in m7.forward_dist(torch.from_numpy(x7[:, pi] * si)[None]))
        b7, vb7 = b7[:, po] * so, vb7[:, po]
        n7 = len(spec7.outputs)
        for args, mean, std, what in (((), (a7 + b7) / 2, np.sqrt((va7 + vb7) / 2 + (a7 - b7) ** 2 / 4), "averaged"),
                                      (("--once",), a7, np.sqrt(va7), "--once")):
            out7 = tmp / f"mirror{len(args)}.vfeat"
            run_cpp(tool, "run", str(tmp / "mirror" / "model.vnn"), str(drive), str(out7), *args)
            c7 = vf.read_feature_file(out7).data
            err = np.abs(c7[:, :n7] - mean).max()
            rel = np.abs(c7[:, n7:] / std - 1).max()
            check(err < 1e-4 and rel < 1e-4, f"velest-nn run {what}: C++ against PyTorch's mean {err:.3g}, "
                  f"std {rel:.3g} relative")

        again = train.train(train.parse_args(common + ["--arch", "rnn2", "--activation", "tanh", "--epochs", "2",
                                                       "--out", str(tmp / "rnn2b")]))
        check([h[1] for h in again["history"]] == l2[:2], "the same seed reproduces the same training losses")

        r = subprocess.run([tool, "info", str(tmp / "data" / "synth_00.vfeat")], capture_output=True, text=True)
        check(r.returncode == 1 and "not a velest weights file" in r.stderr, "a feature file is refused as weights")
    print("smoke test:", "FAILED: " + "; ".join(failures) if failures else "passed")
    return 1 if failures else 0


if __name__ == "__main__":
    for k, v in train._ENV.items():
        os.environ.setdefault(k, v)
    sys.exit(main())
