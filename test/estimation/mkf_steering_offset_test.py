#!/usr/bin/python3
"""The default MKF learns the steering sensor's offset (estimation/include/velest/estimation/steering_offset.hpp),
and a randomised car's offset then no longer passes for vy.

velest-sim drives of randomised cars (`--vary`: the steering offset +-0.5 deg on top of the sensor's own, wheel
radii, mass, tyres, IMU mounting; 60 s autocross): seeds 31 and 32 on flat asphalt, seed 33 on a wet surface with
the steering sensor silent for 3 s. velest-eval-run with the shipped car file, and with the same file at
`steering_offset_tau_s = 0` (the angle as the sensor reads it). Passes when
- on each drive the learnt offset is within 0.0015 rad (0.09 deg) of the sensor's true one (the drive's meta
  file, `steering_sensor_offset_rad`), from at least 5 s of samples (measured 0.00028, 0.00088 and 0.00014 rad off,
  from 23, 25 and 21 s);
- pooled over the three, the MKF's vy RMSE with the learnt offset is below 0.95 of the one without (measured
  0.191 against 0.207 m/s) and its vx RMSE no more than 1.02 of it (0.119 against 0.121).

usage: mkf_steering_offset_test.py VELEST_SIM VELEST_EVAL_RUN CAR_TOML WORK_DIR
"""
import os
import re
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools", "eval"))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import numpy as np  # noqa: E402
import velest_eval as ve  # noqa: E402  (the project's evaluation: its CSV reader and error definitions)
from mkf_learning import car_files, run_drive  # noqa: E402

MAX_OFFSET_ERROR_RAD = 0.0015
MIN_SAMPLES = 1000  # 5 s at 200 Hz


def true_offset(meta):
    m = re.search(r"^steering_sensor_offset_rad = (\S+)", open(meta).read(), re.M)
    if not m:
        raise SystemExit("FAIL %s has no steering_sensor_offset_rad" % meta)
    return float(m.group(1))


def main():
    sim, runner, car, work = sys.argv[1:5]
    os.makedirs(work, exist_ok=True)
    cars = car_files(car, work, "steering_offset_tau_s")
    failures = []
    errors = {"on": {"vx_m_s": [], "vy_m_s": []}, "off": {"vx_m_s": [], "vy_m_s": []}}
    drives = (("flat_31", 31, "flat", []), ("flat_32", 32, "flat", []),
              ("wet_33", 33, "wet", ["--fault", "dropout:steering@15-18"]))
    for name, seed, surface, extra in drives:
        truth, est = run_drive(sim, runner, cars, work, name, seed, surface, 60, extra)
        for mode in cars:
            for state in ("vx_m_s", "vy_m_s"):
                errors[mode][state].append(ve.drive_errors(truth, est[mode], state, 1.0))
        learnt = float(est["on"]["steering_offset_rad"][-1])
        samples = int(est["on"]["steering_offset_samples"][-1])
        if np.any(est["off"]["steering_offset_rad"] != 0.0):
            failures.append("%s: an offset learnt at steering_offset_tau_s = 0" % name)
        prefix = os.path.join(work, name)
        want = true_offset(prefix + ".meta.toml")
        print("%-8s true offset %+.5f rad, learnt %+.5f (%d samples): %.5f off" %
              (name, want, learnt, samples, abs(learnt - want)))
        if not abs(learnt - want) < MAX_OFFSET_ERROR_RAD:
            failures.append("%s: learnt offset %.5f is %.5f rad from the true %.5f (not below %.4f)" %
                            (name, learnt, abs(learnt - want), want, MAX_OFFSET_ERROR_RAD))
        if samples < MIN_SAMPLES:
            failures.append("%s: %d samples, fewer than %d" % (name, samples, MIN_SAMPLES))
    rms = {m: {s: ve.rms(np.concatenate(e)) for s, e in v.items()} for m, v in errors.items()}
    print("pooled MKF RMSE, learnt offset: vx %.3f vy %.3f; the angle as read: vx %.3f vy %.3f m/s" %
          (rms["on"]["vx_m_s"], rms["on"]["vy_m_s"], rms["off"]["vx_m_s"], rms["off"]["vy_m_s"]))
    if not rms["on"]["vy_m_s"] < 0.95 * rms["off"]["vy_m_s"]:
        failures.append("vy RMSE %.3f not below 0.95 x %.3f" % (rms["on"]["vy_m_s"], rms["off"]["vy_m_s"]))
    if not rms["on"]["vx_m_s"] <= 1.02 * rms["off"]["vx_m_s"]:
        failures.append("vx RMSE %.3f above 1.02 x %.3f" % (rms["on"]["vx_m_s"], rms["off"]["vx_m_s"]))
    for f in failures:
        print("FAIL " + f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
