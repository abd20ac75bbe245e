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
import subprocess
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools", "eval"))
import numpy as np  # noqa: E402
import velest_eval as ve  # noqa: E402  (the project's evaluation: its CSV reader and error definitions)

MAX_OFFSET_ERROR_RAD = 0.0015
MIN_SAMPLES = 1000  # 5 s at 200 Hz


def car_files(car, work):
    """The shipped car file as is and without the learning, each without a network (velest-eval-run runs the MKF
    alone; the weights path is relative to the shipped file, which the copies are not beside)."""
    text = re.sub(r"^weights = .*$", 'weights = ""', open(car).read(), flags=re.M)
    off, n = re.subn(r"^steering_offset_tau_s = .*$", "steering_offset_tau_s = 0", text, flags=re.M)
    if n != 1:
        raise SystemExit("FAIL %s has no steering_offset_tau_s line" % car)
    paths = {}
    for name, body in (("on", text), ("off", off)):
        paths[name] = os.path.join(work, "car_%s.toml" % name)
        with open(paths[name], "w") as f:
            f.write(body)
    return paths


def true_offset(meta):
    m = re.search(r"^steering_sensor_offset_rad = (\S+)", open(meta).read(), re.M)
    if not m:
        raise SystemExit("FAIL %s has no steering_sensor_offset_rad" % meta)
    return float(m.group(1))


def main():
    sim, runner, car, work = sys.argv[1:5]
    os.makedirs(work, exist_ok=True)
    cars = car_files(car, work)
    failures = []
    errors = {"on": {"vx_m_s": [], "vy_m_s": []}, "off": {"vx_m_s": [], "vy_m_s": []}}
    drives = (("flat_31", 31, "flat", []), ("flat_32", 32, "flat", []),
              ("wet_33", 33, "wet", ["--fault", "dropout:steering@15-18"]))
    for name, seed, surface, extra in drives:
        prefix = os.path.join(work, name)
        subprocess.run([sim, "drive", "--out", prefix, "--track", "autocross", "--surface", surface, "--duration",
                        "60", "--seed", str(seed), "--vary", str(seed)] + extra, check=True,
                       stdout=subprocess.DEVNULL)
        truth, _ = ve.read_table(prefix + ".truth.csv")
        for mode, cfg in cars.items():
            out = "%s.%s.csv" % (prefix, mode)
            subprocess.run([runner, "--config", cfg, "--truth", prefix + ".truth.csv", "--out", out, prefix + ".log"],
                           check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            est, _ = ve.read_table(out)
            for state in ("vx_m_s", "vy_m_s"):
                errors[mode][state].append(ve.drive_errors(truth, est, state, 1.0))
            if mode == "on":
                learnt = float(est["steering_offset_rad"][-1])
                samples = int(est["steering_offset_samples"][-1])
            elif np.any(est["steering_offset_rad"] != 0.0):
                failures.append("%s: an offset learnt at steering_offset_tau_s = 0" % name)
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
