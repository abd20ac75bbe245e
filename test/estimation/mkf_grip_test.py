#!/usr/bin/python3
"""The default MKF's surface grip, a state of the filter: it follows the surface, and a launch's wheelspin
does not take vx with it.

The grip scales both tyre maps (MkfTyreConfig::grip_init: 1 is the car file's tyres, on the dry asphalt
they were identified on); the wheel update measures it, a wheel's slip against the speed the IMUs'
accelerations integrate. velest-sim drives (seed 12, 40 s autocross on flat asphalt, wet asphalt and
gravel; seed 11, a 15 s acceleration run on gravel), velest-eval-run with the shipped car file. Passes when
- on the autocrosses, the grip (while vx > 5 m/s) has its median on flat asphalt within 0.85-1.2, on
  gravel below 0.7 of that and on wet asphalt between the two, and it spans (10th to 90th percentile) less
  than 0.25 on each (measured: 1.01, 0.58 and 0.82, spans 0.08, 0.05, 0.06; the slip-slope estimate of
  before spanned 0.47-0.88, its 90th percentile at 1.25-1.3 on every surface);
- on the gravel launch, where all four wheels spin at the tyres' peak (15-17 %), vx is within 0.6 m/s RMS
  of the truth (measured 0.37; with the slip-slope estimate, which took the equal slips for a stiff tyre
  and went to 1.3, 1.14).

usage: mkf_grip_test.py VELEST_SIM VELEST_EVAL_RUN CAR_TOML WORK_DIR
"""
import os
import subprocess
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools", "eval"))
import numpy as np  # noqa: E402
import velest_eval as ve  # noqa: E402  (the project's evaluation: its CSV reader and error definitions)


def run(sim, runner, car, work, name, track, surface, seed, duration):
    prefix = os.path.join(work, name)
    subprocess.run([sim, "drive", "--out", prefix, "--track", track, "--surface", surface, "--duration",
                    str(duration), "--seed", str(seed)], check=True, stdout=subprocess.DEVNULL)
    out = prefix + ".mkf.csv"
    subprocess.run([runner, "--config", car, "--truth", prefix + ".truth.csv", "--out", out, prefix + ".log"],
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    truth, _ = ve.read_table(prefix + ".truth.csv")
    est, _ = ve.read_table(out)
    grip = est["grip"][est["vx_m_s"] > 5.0]
    p10, p50, p90 = np.percentile(grip, [10, 50, 90])
    vx = ve.rms(ve.drive_errors(truth, est, "vx_m_s", 1.0))
    print("%-13s grip median %.3f, 10th-90th percentile %.3f-%.3f; MKF vx RMSE %.3f m/s" % (name, p50, p10, p90, vx))
    return p50, p90 - p10, vx


def main():
    sim, runner, car, work = sys.argv[1:5]
    os.makedirs(work, exist_ok=True)
    grip = {}
    failures = []
    for surface in ("flat", "wet", "gravel"):
        median, span, _ = run(sim, runner, car, work, "autocross_" + surface, "autocross", surface, 12, 40)
        grip[surface] = median
        if not span < 0.25:
            failures.append("%s: the grip spans %.3f (10th to 90th percentile), not below 0.25" % (surface, span))
    if not 0.85 <= grip["flat"] <= 1.2:
        failures.append("flat asphalt: grip median %.3f outside 0.85-1.2" % grip["flat"])
    if not grip["gravel"] < 0.7 * grip["flat"]:
        failures.append("gravel: grip median %.3f not below 0.7 x flat's %.3f" % (grip["gravel"], grip["flat"]))
    if not grip["gravel"] < grip["wet"] < grip["flat"]:
        failures.append("wet: grip median %.3f not between gravel's and flat's" % grip["wet"])
    _, _, vx = run(sim, runner, car, work, "launch_gravel", "acceleration", "gravel", 11, 15)
    if not vx < 0.6:
        failures.append("gravel launch: MKF vx RMSE %.3f m/s not below 0.6" % vx)
    for f in failures:
        print("FAIL " + f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
