#!/usr/bin/python3
"""The default MKF learns the wheels' relative rolling radii (estimation/include/velest/estimation/wheel_radius.hpp),
and a randomised car's radius errors (+-2 %) then no longer pass for slip.

velest-sim drives of randomised cars (`--vary`: wheel radii, mass, tyres, IMU mounting; 40 s autocross):
seed 21 and 22 on flat asphalt, seed 22 on gravel with the rear-left inverter silent for 5 s (no sample is
taken while a wheel is missing). velest-eval-run with the shipped car file, and with the same file at
`wheel_radius_tau_s = 0` (the car file's radii as they are). Passes when
- on each drive, every wheel's learnt radius relative to the four's mean is within 0.4 % of its true one
  (the drive's meta file; measured 0.07 %, 0.07 % and 0.19 %), from at least 50 samples (1163, 1479, 143);
- pooled over the three, the MKF's vx RMSE with the learnt radii is below 0.8 of the one without (measured
  0.095 against 0.181 m/s) and its vy RMSE no more than 1.05 of it (measured 0.110 against 0.141; with the
  steering offset learnt in both, stop 32; before it 0.108 against 0.208 and 0.179 against 0.193).

usage: mkf_wheel_radius_test.py VELEST_SIM VELEST_EVAL_RUN CAR_TOML WORK_DIR
"""
import os
import re
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools", "eval"))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import numpy as np  # noqa: E402
import velest_eval as ve  # noqa: E402  (the project's evaluation: its CSV reader and error definitions)
from mkf_learning import car_files, run_drive  # noqa: E402

WHEELS = ("fl", "fr", "rl", "rr")


def true_scales(meta):
    text = open(meta).read()
    s = [float(re.search(r"^wheel_radius_scale_%s = (\S+)" % w, text, re.M).group(1)) for w in WHEELS]
    return np.array(s)


def main():
    sim, runner, car, work = sys.argv[1:5]
    os.makedirs(work, exist_ok=True)
    cars = car_files(car, work, "wheel_radius_tau_s")
    failures = []
    errors = {"on": {"vx_m_s": [], "vy_m_s": []}, "off": {"vx_m_s": [], "vy_m_s": []}}
    drives = (("flat_21", 21, "flat", []), ("flat_22", 22, "flat", []),
              ("gravel_22", 22, "gravel", ["--fault", "dropout:inverter_rl@10-15"]))
    for name, seed, surface, extra in drives:
        truth, est = run_drive(sim, runner, cars, work, name, seed, surface, 40, extra)
        for mode in cars:
            for state in ("vx_m_s", "vy_m_s"):
                errors[mode][state].append(ve.drive_errors(truth, est[mode], state, 1.0))
        learnt = np.array([est["on"]["radius_%s_m" % w][-1] for w in WHEELS])
        samples = int(est["on"]["radius_samples"][-1])
        prefix = os.path.join(work, name)
        scales = true_scales(prefix + ".meta.toml")
        want = scales / scales.mean()
        got = learnt / learnt.mean()
        worst = float(np.max(np.abs(got - want)))
        print("%-10s true radii / mean %s, learnt %s (%d samples): worst %.2f %%" %
              (name, np.round(want, 4), np.round(got, 4), samples, 100 * worst))
        if not worst < 0.004:
            failures.append("%s: a learnt relative radius is %.2f %% off (not below 0.4 %%)" % (name, 100 * worst))
        if samples < 50:
            failures.append("%s: %d samples, fewer than 50" % (name, samples))
    rms = {m: {s: ve.rms(np.concatenate(e)) for s, e in v.items()} for m, v in errors.items()}
    print("pooled MKF RMSE, learnt radii: vx %.3f vy %.3f; the car file's: vx %.3f vy %.3f m/s" %
          (rms["on"]["vx_m_s"], rms["on"]["vy_m_s"], rms["off"]["vx_m_s"], rms["off"]["vy_m_s"]))
    if not rms["on"]["vx_m_s"] < 0.8 * rms["off"]["vx_m_s"]:
        failures.append("vx RMSE %.3f not below 0.8 x %.3f" % (rms["on"]["vx_m_s"], rms["off"]["vx_m_s"]))
    if not rms["on"]["vy_m_s"] <= 1.05 * rms["off"]["vy_m_s"]:
        failures.append("vy RMSE %.3f above 1.05 x %.3f" % (rms["on"]["vy_m_s"], rms["off"]["vy_m_s"]))
    for f in failures:
        print("FAIL " + f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
