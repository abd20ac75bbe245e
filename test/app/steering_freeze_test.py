#!/usr/bin/python3
"""A steering sensor that freezes (frames keep coming with the last angle): velest-sim's 50 s autocross with
`freeze:steering@30-end` (the freeze starts on a straight; the next corner begins at 34 s) and its clean twin,
replayed by velest with the shipped car file (the default fused output, the committed RNN-1) and with the same
file at `steering_freeze_span_rad = 0` (no freeze test). Without the test the angle the sensor froze at goes on
into the MKF's tyre model and the network: fused vy 0.333 m/s RMS, sent valid with an error above 3 std in 672
cycles (with it 0.065 and 7; an 80 s version of the drive: 0.589 and 2,365 against 0.076 and 7). Passes when
- clean twin: every row the same with and without the test (a healthy, noisy sensor never freezes);
- frozen, from 35 s on: vy sent valid in no more than 1 % of the cycles and the network skipped (gru_usable 0)
  in at least 99 % (its steering input is stale);
- frozen, the whole drive: vy sent valid with an error above 3 std in at most 30 cycles (measured 7), and fewer
  than a tenth of the cycles it is without the test.

usage: steering_freeze_test.py VELEST VELEST_SIM SOURCE_DIR WORK_DIR
"""
import os
import re
import subprocess
import sys

import numpy as np

FREEZE_S, CHECK_FROM_S, DURATION_S = 30.0, 35.0, 50
WARMUP_S = 1.0


def read(path):
    """A CSV with '#' comments as {column: float array} (text columns NaN)."""
    lines = [ln for ln in open(path).read().splitlines() if ln and not ln.startswith("#")]
    head = lines[0].split(",")
    def num(x):
        try:
            return float(x)
        except ValueError:
            return float("nan")
    rows = np.array([[num(x) for x in ln.split(",")[:len(head)]] for ln in lines[1:]])
    return {h: rows[:, i] for i, h in enumerate(head)}


def main():
    velest, sim, src, work = sys.argv[1:5]
    os.makedirs(work, exist_ok=True)
    shipped = os.path.join(src, "app/config/fs-car.toml")
    text = open(shipped).read().replace('weights = "../../nn/models/rnn1.vnn"',
                                        'weights = "%s"' % os.path.join(src, "nn/models/rnn1.vnn"))
    off, n = re.subn(r"^steering_freeze_span_rad = .*$", "steering_freeze_span_rad = 0", text, flags=re.M)
    if n != 1:
        print("steering_freeze_test: FAIL: %s has no steering_freeze_span_rad line" % shipped)
        return 1
    cars = {"on": shipped, "off": os.path.join(work, "car_off.toml")}
    with open(cars["off"], "w") as f:
        f.write(off)
    failures = []
    est = {}
    for name, fault in (("clean", []), ("frozen", ["--fault", "freeze:steering@%g-end" % FREEZE_S])):
        prefix = os.path.join(work, name)
        subprocess.run([sim, "drive", "--out", prefix, "--track", "autocross", "--track-seed", "7771", "--surface",
                        "flat", "--duration", str(DURATION_S), "--seed", "7771"] + fault, check=True,
                       stdout=subprocess.DEVNULL)
        t0 = re.search(r"^# t0_unix_s: *(\S+)", open(prefix + ".truth.csv").read(), re.M).group(1)
        for mode, car in cars.items():
            out = "%s.%s.csv" % (prefix, mode)
            r = subprocess.run([velest, "replay", prefix + ".log", "--t0", t0, "--config", car, "--quiet",
                                "--out", out], capture_output=True, text=True)
            if r.returncode != 0:
                failures.append("velest replay %s (%s): exit %d: %s" % (name, mode, r.returncode, r.stderr[-400:]))
                continue
            est[(name, mode)] = read(out)
    if failures:
        for f in failures:
            print("steering_freeze_test: FAIL: " + f)
        return 1
    a, b = est[("clean", "on")], est[("clean", "off")]
    same = all(np.array_equal(a[c], b[c], equal_nan=True) for c in a)
    print("clean twin: %s with and without the freeze test" % ("identical" if same else "DIFFERENT"))
    if not same:
        failures.append("the clean drive's estimates change with the freeze test (a false freeze)")
    truth = read(os.path.join(work, "frozen.truth.csv"))
    wrong = {}
    for mode in cars:
        e = est[("frozen", mode)]
        n = min(len(e["t_s"]), len(truth["t_s"]))
        t = e["t_s"][:n]
        err = e["vy_m_s"][:n] - truth["vy_m_s"][:n]
        valid = (e["valid"][:n].astype(int) >> 1) & 1
        keep = t >= WARMUP_S
        wrong[mode] = int(np.sum(keep & (valid == 1) & (np.abs(err) > 3 * e["vy_std"][:n])))
        late = t >= CHECK_FROM_S
        valid_share = float(np.mean(valid[late]))
        skipped = float(np.mean(e["gru_usable"][:n][late] == 0))
        print("frozen, test %s: fused vy RMSE %.3f m/s; from %.0f s vy valid in %.1f %%, network skipped in %.1f %%; "
              "valid with |error| > 3 std in %d cycles" % (mode, float(np.sqrt(np.mean(err[keep] ** 2))),
                                                          CHECK_FROM_S, 100 * valid_share, 100 * skipped, wrong[mode]))
        if mode == "on":
            if valid_share > 0.01:
                failures.append("vy valid in %.1f %% of the cycles after %.0f s" % (100 * valid_share, CHECK_FROM_S))
            if skipped < 0.99:
                failures.append("the network skipped in only %.1f %% of the cycles after %.0f s" %
                                (100 * skipped, CHECK_FROM_S))
    if wrong["on"] > 30 or not wrong["on"] < 0.1 * wrong["off"]:
        failures.append("vy valid with |error| > 3 std in %d cycles (without the test %d)" % (wrong["on"], wrong["off"]))
    for f in failures:
        print("steering_freeze_test: FAIL: " + f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
