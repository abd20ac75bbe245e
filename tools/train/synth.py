#!/usr/bin/python3
"""Synthetic drives for developing and testing the training pipeline before
the simulator's data exists: a kinematic car on a random smooth path, with
sensor noise and biases, written as feature files (every signal, target.* =
truth.* = the true states). Not a vehicle model: just learnable dynamics
with the right shapes and units.

    /usr/bin/python3 tools/train/synth.py OUT_DIR [--drives 4] [--seconds 30] [--seed 1]
"""

from __future__ import annotations

import argparse
import pathlib
import sys

import numpy as np

import velest_formats as vf

WHEEL_RADIUS_M = 0.231
HALF_TRACK_M = 0.6
WHEELBASE_M = 1.53


def smooth_random(n: int, rng, scale: float, corr_steps: float) -> np.ndarray:
    k = max(int(corr_steps), 1)
    w = rng.normal(size=n + 4 * k)
    kernel = np.exp(-0.5 * (np.arange(-2 * k, 2 * k + 1) / k) ** 2)
    s = np.convolve(w, kernel / np.sqrt((kernel**2).sum()), mode="same")[2 * k : 2 * k + n]
    return scale * s


def drive(seconds: float, rate_hz: float, rng) -> vf.FeatureTable:
    n = int(seconds * rate_hz)
    dt = 1.0 / rate_hz
    vx = np.clip(12.0 + np.cumsum(smooth_random(n, rng, 0.6, 0.5 * rate_hz)) * dt * 8, 2.0, 25.0)
    yaw = smooth_random(n, rng, 0.5, 0.8 * rate_hz)
    beta = 0.08 * np.tanh(yaw * vx / 10.0)  # sideslip grows with lateral acceleration
    vy = beta * vx
    ax = np.gradient(vx, dt) - yaw * vy
    ay = np.gradient(vy, dt) + yaw * vx
    torque = 15.0 * np.gradient(vx, dt)
    slip = 0.02 * np.tanh(torque / 60.0)
    steer = np.arctan(yaw * WHEELBASE_M / np.maximum(vx, 1.0)) + 0.02 * beta
    cols = {
        "imu1_ax": ax + 0.05 + 0.2 * rng.normal(size=n),
        "imu1_ay": ay - 0.03 + 0.2 * rng.normal(size=n),
        "imu1_yaw_rate": yaw + 0.005 + 0.01 * rng.normal(size=n),
        "imu2_ax": ax - 0.02 + 0.3 * rng.normal(size=n),
        "imu2_ay": ay + 0.04 + 0.3 * rng.normal(size=n),
        "imu2_yaw_rate": yaw - 0.003 + 0.015 * rng.normal(size=n),
        "steering_angle": steer + 0.002 * rng.normal(size=n),
    }
    for side, sgn in (("l", -1.0), ("r", 1.0)):
        v_side = vx + sgn * yaw * HALF_TRACK_M
        cols[f"torque_f{side}"] = 0.4 * torque + 2 * rng.normal(size=n)
        cols[f"torque_r{side}"] = 0.6 * torque + 2 * rng.normal(size=n)
        cols[f"wheel_speed_f{side}"] = v_side / WHEEL_RADIUS_M * (1 + 0.5 * slip) + 0.2 * rng.normal(size=n)
        cols[f"wheel_speed_r{side}"] = v_side / WHEEL_RADIUS_M * (1 + slip) + 0.2 * rng.normal(size=n)
    # The velocity sensors: optical at every step, GNSS held for 10 steps (20 Hz at
    # 200 Hz). Their noise has its own generator, so the other columns are the
    # same as before they existed.
    vrng = np.random.default_rng(int(rng.bit_generator.state["state"]["state"] % (1 << 63)))
    hold = np.arange(n) // 10 * 10
    cols["optical_vx"] = vx + 0.02 * vrng.normal(size=n)
    cols["optical_vy"] = vy + 0.02 * vrng.normal(size=n)
    cols["gnss_vx"] = (vx + 0.05 * vrng.normal(size=n))[hold]
    cols["gnss_vy"] = (vy + 0.05 * vrng.normal(size=n))[hold]
    states = {"vx": vx, "vy": vy, "yaw_rate": yaw, "ax": ax, "ay": ay}
    names, units = vf.standard_columns(vf.SIGNALS, vf.OUTPUTS, vf.OUTPUTS)
    data = np.stack([cols[s] for s in vf.SIGNALS] + [states[o] for o in vf.OUTPUTS] * 2, axis=1)
    return vf.FeatureTable(rate_hz, 0.0, names, units, "source=synth\n", data.astype(np.float32))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out_dir")
    ap.add_argument("--drives", type=int, default=4)
    ap.add_argument("--seconds", type=float, default=30.0)
    ap.add_argument("--rate", type=float, default=200.0)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args(argv)
    out = pathlib.Path(a.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(a.seed)
    for i in range(a.drives):
        t = drive(a.seconds, a.rate, rng)
        t.meta += f"seed={a.seed}\ndrive={i}\n"
        vf.write_feature_file(out / f"synth_{i:02d}.vfeat", t)
    print(f"synth: {a.drives} drives of {a.seconds} s at {a.rate} Hz in {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
