"""What test_mkf_wheel_radius and test_mkf_steering_offset share: velest-sim drives of randomised cars, each run
through velest-eval-run (the MKF alone) with the shipped car file and with one of its learnings switched off.

    cars = car_files(car_toml, work, "wheel_radius_tau_s")      # {"on": path, "off": path}
    truth, est = run_drive(sim, runner, cars, work, "flat_21", 21, "flat", 40, extra_args)
    # est["on"], est["off"]: velest-eval-run's CSV tables
"""
import os
import re
import subprocess
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools", "eval"))
import velest_eval as ve  # noqa: E402  (the project's evaluation: its CSV reader and error definitions)


def car_files(car, work, tau_key):
    """The shipped car file as is ("on") and with `tau_key = 0` ("off"), each without a network (velest-eval-run
    runs the MKF alone; the weights path is relative to the shipped file, which the copies are not beside)."""
    text = re.sub(r"^weights = .*$", 'weights = ""', open(car).read(), flags=re.M)
    off, n = re.subn(r"^%s = .*$" % re.escape(tau_key), "%s = 0" % tau_key, text, flags=re.M)
    if n != 1:
        raise SystemExit("FAIL %s has no %s line" % (car, tau_key))
    paths = {}
    for name, body in (("on", text), ("off", off)):
        paths[name] = os.path.join(work, "car_%s.toml" % name)
        with open(paths[name], "w") as f:
            f.write(body)
    return paths


def run_drive(sim, runner, cars, work, name, seed, surface, duration_s, extra=()):
    """A `--vary SEED` autocross drive, then velest-eval-run with each car file: (truth, {mode: table})."""
    prefix = os.path.join(work, name)
    subprocess.run([sim, "drive", "--out", prefix, "--track", "autocross", "--surface", surface, "--duration",
                    str(duration_s), "--seed", str(seed), "--vary", str(seed)] + list(extra), check=True,
                   stdout=subprocess.DEVNULL)
    truth, _ = ve.read_table(prefix + ".truth.csv")
    est = {}
    for mode, cfg in cars.items():
        out = "%s.%s.csv" % (prefix, mode)
        subprocess.run([runner, "--config", cfg, "--truth", prefix + ".truth.csv", "--out", out, prefix + ".log"],
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        est[mode], _ = ve.read_table(out)
    return truth, est
