#!/usr/bin/env python3
"""A car without wheel speeds (issue 17): the sample drive with every inverter
frame removed, replayed by velest (MKF alone, and the default fused output with
the committed RNN-1, whose wheel-speed inputs are then missing). What the MKF
must do there: estimate the yaw rate and the accelerations from the IMUs and
send them valid (off by more than 3 std in at most 1% of the cycles); never
send vx or vy valid with an error above 3 of its standard deviations. Before the fix the IMU bias calibration waited for ever
for a standstill only wheel speeds can show, with the IMU updates off: every
state stayed 0 and invalid.

  no_wheels_test.py <velest> <source-dir> <work-dir>      (exit 0: ok)
"""
from __future__ import annotations

import math
import pathlib
import subprocess
import sys

STATES = (("vx", "vx_m_s", "vx_std"), ("vy", "vy_m_s", "vy_std"), ("yaw_rate", "yaw_rate_rad_s", "yaw_rate_std"),
          ("ax", "ax_m_s2", "ax_std"), ("ay", "ay_m_s2", "ay_std"))
INVERTERS = ("110#", "111#", "112#", "113#")
WARMUP_S = 1.0


def table(path: pathlib.Path) -> tuple[list[str], list[list[float]]]:
    rows = [line for line in path.read_text().splitlines() if line and not line.startswith("#")]
    head = rows[0].split(",")
    def num(x: str) -> float:
        try:
            return float(x)
        except ValueError:
            return math.nan  # the truth's text columns (surface, event)
    return head, [[num(x) for x in r.split(",")[:len(head)]] for r in rows[1:]]


def main() -> int:
    velest, src, work = sys.argv[1], pathlib.Path(sys.argv[2]), pathlib.Path(sys.argv[3])
    work.mkdir(parents=True, exist_ok=True)
    sample = src / "test/data/sim/sample"
    log = work / "no_wheels.log"
    kept = [line for line in (sample.parent / "sample.log").read_text().splitlines()
            if not any(f" {i}" in line for i in INVERTERS)]
    log.write_text("\n".join(kept) + "\n")
    th, truth = table(sample.parent / "sample.truth.csv")
    failures = []
    for output in ("mkf", "fused"):
        out = work / f"{output}.csv"
        r = subprocess.run([velest, "replay", str(log), "--output", output, "--out", str(out)],
                           capture_output=True, text=True, cwd=src)
        if r.returncode != 0:
            failures.append(f"velest replay --output {output}: exit {r.returncode}: {r.stderr[-400:]}")
            continue
        eh, est = table(out)
        n = min(len(est), len(truth))
        rows = range(int(WARMUP_S / 0.005), n)
        line = []
        for bit, (name, truth_col, std_col) in enumerate(STATES):
            e_i, t_i, s_i, v_i = eh.index(truth_col), th.index(truth_col), eh.index(std_col), eh.index("valid")
            err = [est[k][e_i] - truth[k][t_i] for k in rows]
            valid = [(int(est[k][v_i]) >> bit) & 1 for k in rows]
            wrong = sum(1 for k, e in zip(rows, err) if valid[k - rows.start] and abs(e) > 3 * est[k][s_i])
            rmse = math.sqrt(sum(e * e for e in err) / len(err))
            share = sum(valid) / len(valid)
            line.append(f"{name} RMSE {rmse:.3f}, valid {100 * share:.1f}%, valid and off by > 3 std {wrong}")
            # vx, vy: never; the IMU states, uncalibrated here: in at most 1% of the cycles (measured:
            # yaw rate 20, ax 10 of 4,810 single cycles; 4 for the yaw rate with the wheel speeds)
            if wrong > (0 if name in ("vx", "vy") else 0.01 * len(err)):
                failures.append(f"--output {output}: {name} sent valid with |error| > 3 std in {wrong} cycles")
            if name in ("yaw_rate", "ax", "ay") and share < 0.95:
                failures.append(f"--output {output}: {name} valid in {100 * share:.1f}% of the cycles (IMUs alive)")
            if name == "yaw_rate" and not rmse < 0.05:
                failures.append(f"--output {output}: yaw rate RMSE {rmse:.3f} rad/s from live IMUs")
        print(f"no wheel speeds, --output {output}: " + "; ".join(line))
    for f in failures:
        print("no_wheels_test: FAIL: " + f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
