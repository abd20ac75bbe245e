#!/usr/bin/python3
"""The default MKF on gravel at the limit: a wheel at a large slip angle does not drag vx and vy.

On loose gravel a tyre at 0.15-0.25 rad of slip angle has little longitudinal stiffness left, and its wheel
spins 10-20 % up or down with almost no torque (velest-sim's combined-slip tyres). The single-track model's
wheel update widens its noise with the wheel's slip angle ([mkf] wheel_heading_slip_per_rad2); without it a
spinning front wheel's speed creeps in through the gate and takes vx and vy with it (tools/eval/README.md).

The drive: velest-sim autocross on gravel at aggression 1.3, seed 7, 60 s. velest replay --output mkf with the
shipped configuration, and with the same file but wheel_heading_slip_per_rad2 = 0. Passes when the shipped
one's vx and vy RMSE against ground truth are both below 0.92 of the other's (measured: 0.76 and 0.91).

usage: mkf_slip_angle_test.py VELEST_SIM VELEST CAR_TOML WORK_DIR
"""
import os
import re
import subprocess
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools", "eval"))
import velest_eval as ve  # noqa: E402  (the project's evaluation: its CSV reader and error definitions)


def t0_of(truth):
    return next(c.split(":", 1)[1].strip() for c in ve.comments_of(truth) if c.startswith("t0_unix_s:"))


def rmse(truth, est):
    t, _ = ve.read_table(truth)
    e, _ = ve.read_table(est)
    return [ve.rms(ve.drive_errors(t, e, c, 1.0)) for c in ("vx_m_s", "vy_m_s")]


def main():
    sim, velest, car, work = sys.argv[1:5]
    os.makedirs(work, exist_ok=True)
    with open(car) as f:
        text = f.read()
    key = re.compile(r"^wheel_heading_slip_per_rad2\s*=.*$", re.M)
    if len(key.findall(text)) != 1:
        print("FAIL %s: no single wheel_heading_slip_per_rad2 line" % car)
        return 1
    off = os.path.join(work, "off.toml")
    with open(off, "w") as f:
        f.write(key.sub("wheel_heading_slip_per_rad2 = 0.0", text))
    prefix = os.path.join(work, "gravel")
    subprocess.run([sim, "drive", "--out", prefix, "--track", "autocross", "--surface", "gravel", "--aggression",
                    "1.3", "--duration", "60", "--seed", "7"], check=True, stdout=subprocess.DEVNULL)
    truth = prefix + ".truth.csv"
    result = {}
    for name, cfg in (("shipped", car), ("off", off)):
        est = prefix + "." + name + ".csv"
        subprocess.run([velest, "replay", prefix + ".log", "--t0", t0_of(truth), "--config", cfg, "--output", "mkf",
                        "--weights", "", "--quiet", "--out", est], check=True)
        result[name] = rmse(truth, est)
        print("%-8s MKF vx RMSE %.4f m/s, vy RMSE %.4f m/s" % (name, result[name][0], result[name][1]))
    failures = []
    for i, state in enumerate(("vx", "vy")):
        ratio = result["shipped"][i] / result["off"][i]
        print("%s: shipped / without the slip-angle term = %.3f" % (state, ratio))
        if not ratio < 0.92:
            failures.append("%s RMSE %.4f not below 0.92 x %.4f" % (state, result["shipped"][i], result["off"][i]))
    for f in failures:
        print("FAIL " + f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
