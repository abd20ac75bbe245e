#!/usr/bin/env python3
"""--augment-mirror: the left-right mirror image of a window, in normalised units.

- On the paper's 13 inputs and the 5 outputs, a window made of known raw values comes back, once
  denormalised, with ay, yaw rate and steering negated and left and right wheels and torques swapped,
  whatever the (unequal) normalisation of the left and right columns; ax, vx and the wheel order are
  otherwise untouched.
- Mirroring twice gives the window back (an involution), to float rounding.
- A share of 0 leaves a batch alone, a share of 1 mirrors all of it, inputs and targets alike.
- The recorded input ranges (the app's out-of-distribution check) cover the mirrored windows.
- A feature list with a wheel but not its partner is refused with the names.
- The mirror tables name only signals and outputs of features.hpp, and cover every signal.

  test_mirror.py      (exit 0: ok)
"""
from __future__ import annotations

import pathlib
import sys
import tempfile

import numpy as np
import torch

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import synth  # noqa: E402
import train  # noqa: E402
import velest_formats as vf  # noqa: E402


def main() -> int:
    failures = []
    rng = np.random.default_rng(3)
    feats, outs = list(vf.PAPER_FEATURES), list(vf.resolve_outputs("all"))
    in_mean, in_std = rng.normal(0, 2, len(feats)).astype(np.float32), rng.uniform(0.5, 3, len(feats)).astype(np.float32)
    out_mean, out_std = rng.normal(0, 1, len(outs)).astype(np.float32), rng.uniform(0.2, 2, len(outs)).astype(np.float32)
    mx = train.mirror_affine(feats, in_mean, in_std)
    my = train.mirror_affine(outs, out_mean, out_std)

    raw_x = rng.normal(0, 5, (4, 7, len(feats))).astype(np.float32)
    raw_y = rng.normal(0, 5, (4, 7, len(outs))).astype(np.float32)
    xb = torch.from_numpy((raw_x - in_mean) / in_std)
    yb = torch.from_numpy((raw_y - out_mean) / out_std)
    x0, y0 = xb.clone(), yb.clone()
    gen = torch.Generator().manual_seed(1)
    train.augment_mirror(xb, yb, 0.0, mx, my, gen)
    if not (torch.equal(xb, x0) and torch.equal(yb, y0)):
        failures.append("share 0 changed the batch")
    train.augment_mirror(xb, yb, 1.0, mx, my, gen)
    back_x = xb.numpy() * in_std + in_mean
    back_y = yb.numpy() * out_std + out_mean

    def col(names, n):
        return names.index(n)
    expect_x = {
        "imu1_ax": raw_x[..., col(feats, "imu1_ax")], "imu2_ax": raw_x[..., col(feats, "imu2_ax")],
        "imu1_ay": -raw_x[..., col(feats, "imu1_ay")], "imu2_ay": -raw_x[..., col(feats, "imu2_ay")],
        "imu1_yaw_rate": -raw_x[..., col(feats, "imu1_yaw_rate")],
        "imu2_yaw_rate": -raw_x[..., col(feats, "imu2_yaw_rate")],
        "torque_rl": raw_x[..., col(feats, "torque_rr")], "torque_rr": raw_x[..., col(feats, "torque_rl")],
        "wheel_speed_fl": raw_x[..., col(feats, "wheel_speed_fr")],
        "wheel_speed_fr": raw_x[..., col(feats, "wheel_speed_fl")],
        "wheel_speed_rl": raw_x[..., col(feats, "wheel_speed_rr")],
        "wheel_speed_rr": raw_x[..., col(feats, "wheel_speed_rl")],
        "steering_angle": -raw_x[..., col(feats, "steering_angle")],
    }
    expect_y = {"vx": raw_y[..., 0], "vy": -raw_y[..., 1], "yaw_rate": -raw_y[..., 2], "ax": raw_y[..., 3],
                "ay": -raw_y[..., 4]}
    if sorted(expect_x) != sorted(feats) or list(expect_y) != outs:
        failures.append(f"the test's tables do not cover the features {feats} and outputs {outs}")
    for n, e in expect_x.items():
        err = float(np.max(np.abs(back_x[..., col(feats, n)] - e)))
        if err > 1e-4:
            failures.append(f"mirrored input {n}: off by {err:g}")
    for n, e in expect_y.items():
        err = float(np.max(np.abs(back_y[..., col(outs, n)] - e)))
        if err > 1e-4:
            failures.append(f"mirrored output {n}: off by {err:g}")
    train.augment_mirror(xb, yb, 1.0, mx, my, gen)
    err = max(float((xb - x0).abs().max()), float((yb - y0).abs().max()))
    if err > 1e-5:
        failures.append(f"mirroring twice is not the identity: off by {err:g}")

    # the recorded input ranges (build_dataset, on two short synthetic drives) cover the mirrored data
    with tempfile.TemporaryDirectory() as d:
        synth.main([str(pathlib.Path(d) / "data"), "--drives", "2", "--seconds", "12", "--seed", "5"])
        files = str(pathlib.Path(d) / "data" / "*.vfeat")
        base = ["--data", files, "--window", "200", "--warmup", "50", "--out", str(pathlib.Path(d) / "o")]
        plain = train.build_dataset(train.parse_args(base))[9]
        mirr = train.build_dataset(train.parse_args(base + ["--augment-mirror", "0.5"]))[9]
    perm, sign = vf.mirror_map(feats)
    m_lo = np.where(sign > 0, plain["in_min"][perm], -plain["in_max"][perm])
    m_hi = np.where(sign > 0, plain["in_max"][perm], -plain["in_min"][perm])
    if not (np.array_equal(mirr["in_min"], np.minimum(plain["in_min"], m_lo))
            and np.array_equal(mirr["in_max"], np.maximum(plain["in_max"], m_hi))):
        failures.append(f"the ranges with --augment-mirror {mirr} are not the union of {plain} and its mirror")
    j = col(feats, "imu1_ay")
    if not (mirr["in_min"][j] == -mirr["in_max"][j] and plain["in_min"][j] != -plain["in_max"][j]):
        failures.append("imu1_ay's range is not made symmetric by the mirror")

    # the mirror tables name signals and outputs of nn/include/velest/nn/features.hpp (a renamed one would
    # silently stop being mirrored), and every signal is either mirrored or one that a mirror leaves alone
    known = set(vf.SIGNALS) | set(vf.OUTPUTS)
    named = set(vf.MIRROR_NEGATED) | {n for pair in vf.MIRROR_SWAPPED for n in pair}
    if named - known:
        failures.append(f"the mirror tables name unknown signals {sorted(named - known)}")
    unchanged = {"imu1_ax", "imu2_ax", "optical_vx", "gnss_vx", "vx", "ax"}
    if set(vf.SIGNALS) - named - unchanged:
        failures.append(f"signals the mirror does not know: {sorted(set(vf.SIGNALS) - named - unchanged)}")
    vf.mirror_map(list(vf.SIGNALS))  # every signal has its partner

    try:
        vf.mirror_map(["wheel_speed_fl", "imu1_ay"])
        failures.append("a wheel without its partner was accepted")
    except SystemExit as e:
        if "wheel_speed_fr" not in str(e):
            failures.append(f"the refusal does not name the missing partner: {e}")

    for f in failures:
        print("FAIL:", f)
    print("test_mirror:", "ok" if not failures else f"{len(failures)} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
