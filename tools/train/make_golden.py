#!/usr/bin/python3
"""Writes the golden vectors of the C++ GRU tests (test/data/nn): for each case a
weights file (*.vnn) with seeded random weights and a feature file (*.vfeat)
holding a whole input sequence and PyTorch's float32 outputs ("expected.<output>"
columns; for the cases with a variance head also "expected_std.<output>", the
predicted standard deviations). Every case is a version 2 file with the inputs'
ranges; rnn1_tanh_v1.vnn is rnn1_tanh's network in the version 1 format (no
ranges, no variance head), which must still load and give the same outputs. The tanh cases run PyTorch's own nn.GRU (the reference for the gate
order); the leaky-ReLU cases run model.LeakyGru, which this script first checks
against nn.GRU with tanh (and its fast training recurrence against autograd,
tools/train/test_model.py).

    /usr/bin/python3 tools/train/make_golden.py [OUT_DIR]
"""

from __future__ import annotations

import pathlib
import sys

import numpy as np
import torch

import velest_formats as vf
from export import spec_from_model
import test_model
from model import GruNet

CASES = [
    # name, features, outputs, hidden, activation, steps, weight scale[, variance head]
    # (the scale pushes the gates out of their linear range; leaky-ReLU layers
    # are unbounded, and at 2.5x RNN-2's outputs reach 25, where PyTorch's own
    # float32 result is 1.4e-5 from float64: beyond the 1e-5 test, so 2x)
    ("rnn1_tanh", "paper", "all", [64], "tanh", 1000, 2.5),
    ("rnn1_leaky", "paper", "all", [64], "leaky_relu", 400, 2.5),
    ("rnn2_tanh", "paper", "all", [32, 32], "tanh", 400, 2.5),
    ("rnn2_leaky", "paper", "all", [32, 32], "leaky_relu", 400, 2.0),
    # a reduced model (steering + wheel speeds -> vy, 48 units) that runs padded in Rnn1's capacity
    ("reduced_vy", "steering_angle,wheel_speed_fl,wheel_speed_fr,wheel_speed_rl,wheel_speed_rr", "vy", [48], "tanh",
     300, 2.5),
    # Gaussian heads: the mean as above and a log-variance head over the same hidden state
    ("rnn1_tanh_var", "paper", "all", [64], "tanh", 1000, 2.5, True),
    ("rnn2_leaky_var", "paper", "all", [32, 32], "leaky_relu", 400, 2.0, True),
]
V1_COPY = "rnn1_tanh"  # also written as <name>_v1.vnn in the version 1 format

SCALE = {"imu1_ax": 8.0, "imu1_ay": 10.0, "imu2_ax": 8.0, "imu2_ay": 10.0, "imu1_yaw_rate": 1.0,
         "imu2_yaw_rate": 1.0, "steering_angle": 0.3}


def signal_like(name: str, steps: int, rng: np.random.Generator) -> np.ndarray:
    """A smooth random signal with the magnitude of the real one."""
    walk = np.cumsum(rng.normal(size=steps)) / np.sqrt(steps)
    wobble = np.sin(np.arange(steps) / (20 + 30 * rng.random()) + rng.random() * 6)
    noise = 0.1 * rng.normal(size=steps)
    base = walk + wobble + noise
    if name.startswith("wheel_speed"):
        return 60.0 + 30.0 * base
    if name.startswith("torque"):
        return 80.0 * base
    return SCALE.get(name, 1.0) * base


def make_case(out_dir: pathlib.Path, seed: int, name, features, outputs, hidden, activation, steps, scale,
              variance=False) -> None:
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    inputs = vf.resolve_features(features)
    outs = vf.resolve_outputs(outputs)
    model = GruNet(len(inputs), hidden, len(outs), activation=activation, slope=0.2, dropout=0.0, variance=variance)
    with torch.no_grad():  # larger than the default init, so the gates leave their linear range
        for layer in model.layers:
            for p in layer.parameters():
                p.mul_(scale)
        model.dense.weight.mul_(2.0)
    x = np.stack([signal_like(n, steps, rng) for n in inputs], axis=1).astype(np.float32)
    with torch.no_grad():
        model.in_mean.copy_(torch.from_numpy(x.mean(axis=0) + rng.normal(size=len(inputs)).astype(np.float32)))
        model.in_std.copy_(torch.from_numpy(x.std(axis=0) * (0.8 + 0.4 * rng.random(len(inputs)))))
        model.out_mean.copy_(torch.from_numpy(rng.normal(size=len(outs)).astype(np.float32)))
        model.out_std.copy_(torch.from_numpy((0.5 + 3 * rng.random(len(outs))).astype(np.float32)))
        # the training ranges: most of the sequence's own range (so that some steps are outside)
        lo, hi = x.min(axis=0), x.max(axis=0)
        model.in_min.copy_(torch.from_numpy(lo + 0.05 * (hi - lo)))
        model.in_max.copy_(torch.from_numpy(hi - 0.05 * (hi - lo)))
        if variance:  # log-variances spread over a few units, and a calibration factor per output
            model.var_head.weight.copy_(torch.from_numpy(rng.normal(0, 0.6, model.var_head.weight.shape)))
            model.var_head.bias.copy_(torch.from_numpy(rng.normal(-1, 0.5, len(outs))))
            model.var_scale.copy_(torch.from_numpy(0.5 + 1.5 * rng.random(len(outs))))
        model.eval()
        y, var = model.forward_dist(torch.from_numpy(x)[None])
        y64 = model.double()(torch.from_numpy(x).double()[None])[0].numpy()
        model.float()
    y = y[0].numpy()
    err64 = np.abs(y - y64).max()
    vf.write_weights(out_dir / f"{name}.vnn", spec_from_model(model, inputs, outs, 200.0))
    if name == V1_COPY:
        vf.write_weights(out_dir / f"{name}_v1.vnn", spec_from_model(model, inputs, outs, 200.0, version=1))
    cols = inputs + ["expected." + o for o in outs]
    units = [vf.SIGNAL_UNITS[s] for s in inputs] + [vf.OUTPUT_UNITS[o] for o in outs]
    if variance:
        cols += ["expected_std." + o for o in outs]
        units += [vf.OUTPUT_UNITS[o] for o in outs]
        y = np.concatenate([y, np.sqrt(var[0].numpy())], axis=1)
    meta = f"golden={name}\nseed={seed}\nmade_by=tools/train/make_golden.py\ntorch={torch.__version__}\n"
    vf.write_feature_file(out_dir / f"{name}.vfeat",
                          vf.FeatureTable(200.0, 0.0, cols, units, meta, np.concatenate([x, y], axis=1)))
    print(f"make_golden: {name}: {inputs.__len__()} inputs, {hidden} {activation}{' + variance' if variance else ''}, "
          f"{steps} steps, "
          f"|y| max {np.abs(y).max():.3g}, PyTorch float32 vs float64 {err64:.3g}")


def main() -> int:
    out_dir = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else vf.REPO / "test" / "data" / "nn"
    out_dir.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(1)
    if test_model.main() != 0:  # the fast recurrence against autograd, LeakyGru(tanh) against nn.GRU
        raise SystemExit("make_golden: model.LeakyGru differs from autograd or nn.GRU (see above)")
    for i, case in enumerate(CASES):
        make_case(out_dir, 1000 + i, *case)
    return 0


if __name__ == "__main__":
    sys.exit(main())
