#!/usr/bin/python3
"""The default MKF (single-track model) through sensor outages, as the car gets it: velest replay --output mkf.

Drives from velest-sim (autocross, seed 7, 60 s) with
  - all four inverters silent from 30 to 35 s (no wheel speed, no torque),
  - every stream silent from 30 to 35 s (IMUs and steering too),
  - the fault-free drive with an hour's gap in the log after 30 s (velest starts over after [estimator] max_gap_s).
For each: from the fault's start to 1 s after the sensors return, no state is flagged valid while its error
against ground truth exceeds 3 of its own standard deviations; every state is valid (and within 3 std) again
within 1 s of the sensors' return; outside the fault the vy error stays below vy = 0's.

usage: mkf_faults_test.py VELEST_SIM VELEST WORK_DIR
"""
import os
import subprocess
import sys

import numpy as np

STATES = ["vx", "vy", "yaw_rate", "ax", "ay"]
TRUTH_COLS = ["vx_m_s", "vy_m_s", "yaw_rate_rad_s", "ax_m_s2", "ay_m_s2"]


def read_csv(path):
    with open(path) as f:
        lines = [line for line in f if not line.startswith("#")]
    header = lines[0].strip().split(",")
    rows = [line.strip().split(",") for line in lines[1:]]
    wanted = set(["t_s", "valid"] + TRUTH_COLS + [s + "_std" for s in STATES])
    return {h: np.array([float(r[i]) for r in rows]) for i, h in enumerate(header) if h in wanted}


def t0_of(truth):
    with open(truth) as f:
        for line in f:
            if line.startswith("# t0_unix_s:"):
                return line.split(":", 1)[1].strip()
    raise SystemExit("%s: no t0" % truth)


def check(name, truth, est, fault_s, back_s, shift_s=0.0):
    """back_s: when the sensors return (in truth time); shift_s: how far the log after the fault was moved."""
    t = read_csv(truth)
    e = read_csv(est)
    te = e["t_s"]
    # Estimates after a shifted gap belong to truth time te - shift_s.
    tt = np.where(te > fault_s + 1.0, te - shift_s, te) if shift_s else te
    idx = np.clip(np.rint(tt / 0.005).astype(int), 0, len(t["t_s"]) - 1)
    ok = np.abs(t["t_s"][idx] - tt) < 1e-6
    valid = e["valid"].astype(int)
    failures = []
    window = ok & (tt >= fault_s) & (tt < back_s + 1.0)
    for b, (s, c) in enumerate(zip(STATES, TRUTH_COLS)):
        err = e[c][ok] - t[c][idx[ok]]
        std = e[s + "_std"][ok]
        v = (valid[ok] >> b) & 1
        w = window[ok]
        bad = w & (v == 1) & ~(np.abs(err) <= 3.0 * std)
        if bad.any():
            k = np.flatnonzero(bad)[0]
            failures.append("%s: %s flagged valid with error %.3f > 3 x std %.3f at %.3f s (%d such cycles)" %
                            (name, s, err[k], std[k], tt[ok][k], bad.sum()))
        after = np.flatnonzero((tt[ok] >= back_s) & (v == 1) & (np.abs(err) <= 3.0 * std))
        rec = tt[ok][after[0]] - back_s if len(after) else np.inf
        if not rec <= 1.0:
            failures.append("%s: %s not valid within 3 std 1 s after the sensors returned (%.2f s)" % (name, s, rec))
        print("%s: %-8s flagged valid with |error| > 3 std in the fault window: %d cycles; valid again %.3f s after "
              "the sensors returned" % (name, s, bad.sum(), rec))
    outside = ok & ((tt < fault_s) | (tt >= back_s + 1.0)) & (tt > 1.0)
    vy_err = np.sqrt(np.mean((e["vy_m_s"][outside] - t["vy_m_s"][idx[outside]]) ** 2))
    vy0 = np.sqrt(np.mean(t["vy_m_s"][idx[outside]] ** 2))
    print("%s: vy RMSE outside the fault %.3f m/s (vy = 0: %.3f)" % (name, vy_err, vy0))
    if not vy_err < vy0:
        failures.append("%s: vy RMSE %.3f not below vy = 0's %.3f" % (name, vy_err, vy0))
    return failures


def shift_log(src, dst, after_s, by_s):
    with open(src) as f, open(dst, "w") as g:
        t_first = None
        for line in f:
            stamp, rest = line.split(")", 1)
            ts = float(stamp[1:])
            t_first = ts if t_first is None else t_first
            if ts - t_first > after_s:
                ts += by_s
            g.write("(%.6f)%s" % (ts, rest))


def main():
    sim, velest, work = sys.argv[1:4]
    os.makedirs(work, exist_ok=True)
    base = ["--track", "autocross", "--duration", "60", "--seed", "7"]
    inverters = []
    for w in ("fl", "fr", "rl", "rr"):
        inverters += ["--fault", "dropout:inverter_%s@30-35" % w]
    drives = {"inverters_silent": inverters, "all_silent": ["--fault", "dropout:all@30-35"], "nominal": []}
    failures = []
    for name, faults in drives.items():
        prefix = os.path.join(work, name)
        subprocess.run([sim, "drive", "--out", prefix] + base + faults, check=True, stdout=subprocess.DEVNULL)
    # The hour's gap: the nominal drive's log with everything after 30 s moved by 3600 s.
    shift_log(os.path.join(work, "nominal.log"), os.path.join(work, "gap.log"), 30.0, 3600.0)
    runs = [("inverters_silent", "inverters_silent", 30.0, 35.0, 0.0),
            ("all_silent", "all_silent", 30.0, 35.0, 0.0),
            ("gap", "nominal", 30.0, 30.0, 3600.0)]
    for log, truth_of, fault_s, back_s, shift in runs:
        truth = os.path.join(work, truth_of + ".truth.csv")
        est = os.path.join(work, log + ".mkf.csv")
        subprocess.run([velest, "replay", os.path.join(work, log + ".log"), "--t0", t0_of(truth), "--output", "mkf",
                        "--weights", "", "--quiet", "--out", est], check=True)
        failures += check(log, truth, est, fault_s, back_s, shift)
    for f in failures:
        print("FAIL " + f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
