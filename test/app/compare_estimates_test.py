#!/usr/bin/env python3
"""The bench test's health judgement (compare_estimates.check_health) on
synthetic captures: velest's diagnostics frames are judged at the cycle that
sent them (named by the alive counter of the estimate frames before them),
so a loaded machine that sends a cycle's frames 95 ms late is not taken for a
wrong report; a real wrong report (valid while silent) still fails.

  compare_estimates_test.py        (exit 0: ok)
"""
import os
import pathlib
import sys
import tempfile

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import compare_estimates as ce  # noqa: E402

T0_US = 1_780_308_000_000_000
PERIOD_US = 5_000
SILENT_US = (4_000_000, 4_500_000)  # IMU1 silent from 4.0 s to 4.5 s into the capture


def line(us, can_id, raw):
    return "(%s) can0 %03X#%s\n" % (ce.seconds(us), can_id, raw.to_bytes(8, "little").hex().upper())


def capture(late_cycles, lie_at=None):
    """A 6 s capture: sensors at their rates (IMU1 silent in SILENT_US), and
    velest's cycles every 5 ms: the estimate frame (alive counter = grid
    index mod 16) and, at every diagnostics_every-th instant, the diagnostics
    (counter = index / diagnostics_every mod 16) with each sensor's
    flag computed at the cycle's instant. Cycles at the instants (us into the
    capture) in `late_cycles` send their frames 95 ms late. `lie_at`: the
    instant whose diagnostics report IMU1 valid."""
    limits = ce.staleness_ms()
    sensors = [("IMU1", 5_000, "imu1"), ("INVERTER_FL", 10_000, "wheel"), ("INVERTER_FR", 10_000, "wheel"),
               ("INVERTER_RL", 10_000, "wheel"), ("INVERTER_RR", 10_000, "wheel"), ("STEERING", 5_000, "steering")]
    frames = []
    last = {}
    for name, period, _ in sensors:
        can_id = ce.message(name)[0]
        for t in range(T0_US + 1_000, T0_US + 6_000_000, period):
            if name == "IMU1" and SILENT_US[0] <= t - T0_US < SILENT_US[1]:
                continue
            frames.append((t, line(t, can_id, 0)))
    arrivals = {name: sorted(t for t, l in frames if int(l.split()[2].split("#")[0], 16) == ce.message(name)[0])
                for name, _, _ in sensors}
    est_id, est = ce.message("VELEST_EST_VEL")
    diag_id, diag = ce.message("VELEST_DIAG_STATUS")
    flag_names = ["imu1_ok", "inverter_fl_ok", "inverter_fr_ok", "inverter_rl_ok", "inverter_rr_ok", "steering_ok"]
    every = ce.diagnostics_every()
    for k in range((T0_US + 10_000) // PERIOD_US, (T0_US + 6_000_000) // PERIOD_US):
        instant = k * PERIOD_US
        sent = instant + (95_000 if instant - T0_US in late_cycles else 200)
        frames.append((sent, line(sent, est_id, (k % 16) << est["counter"][0])))
        if k % every == 0:
            raw = 0
            for j, (name, _, kind) in enumerate(sensors):
                before = [t for t in arrivals[name] if t <= instant]
                ok = bool(before) and (instant - before[-1]) / 1000 < limits[kind]
                if instant - T0_US == lie_at and name == "IMU1":
                    ok = True
                raw |= int(ok) << diag[flag_names[j]][0]
            raw |= ((k // every) % 16) << diag["counter"][0]
            frames.append((sent + 1, line(sent + 1, diag_id, raw)))
    frames.sort(key=lambda f: f[0])
    return "".join(l for _, l in frames)


def judge(text):
    with tempfile.NamedTemporaryFile("w", suffix=".log", delete=False) as f:
        f.write(text)
    try:
        return ce.check_health(f.name)
    finally:
        os.unlink(f.name)


def main():
    # the diagnostics instants at 4.0 s (IMU1 fresh) and 4.4 s (IMU1 silent) into the capture
    # send 95 ms late, after IMU1 went silent / came back: judged at their send time they look wrong
    late = {4_000_000, 4_400_000}
    failures = []
    if not judge(capture(set())):
        failures.append("a capture of correct diagnostics, sent on time, was judged wrong")
    if not judge(capture(late)):
        failures.append("correct diagnostics sent 95 ms late were judged at their send time")
    if judge(capture(set(), lie_at=4_200_000)):  # IMU1 silent for 200 ms there
        failures.append("diagnostics that reported a silent IMU1 valid passed")
    for f in failures:
        print("compare_estimates_test: FAIL: " + f)
    if failures:
        sys.exit(1)
    print("compare_estimates_test: ok")


if __name__ == "__main__":
    main()
