#!/usr/bin/python3
"""tools/eval/velest_eval.py end to end on the synthetic drive that test_eval_runner writes:
runner (both modes), reference target, Table III, consistency and the six plots."""
import csv
import os
import subprocess
import sys

import numpy as np

runner, source, work = sys.argv[1:4]
script = os.path.join(source, "tools", "eval", "velest_eval.py")
log = os.path.join(work, "synthetic.log")
out = os.path.join(work, "eval")
r = subprocess.run(["/usr/bin/python3", script, "all", log, "--out", out, "--runner", runner], capture_output=True,
                   text=True)
print(r.stdout[-3000:], r.stderr[-3000:])
assert r.returncode == 0, "velest_eval.py all failed"

rows = list(csv.DictReader(open(os.path.join(out, "table.csv"))))
get = {(x["against"], x["estimator"], x["state"]): float(x["rmse"]) for x in rows}
# The synthetic drive has rear-axle sideslip: the baseline misses it, the reference follows it.
assert get[("truth", "reference", "vy")] < 0.05, get
assert get[("truth", "baseline", "vy")] > 3 * get[("truth", "reference", "vy")], get
assert get[("truth", "reference", "vx")] < 0.05, get
assert get[("target", "reference", "vy")] < get[("truth", "baseline", "vy")], get
for state in ("vx", "vy", "yaw rate", "ay", "ax"):
    for est in ("baseline", "reference"):
        for against in ("truth", "target"):
            assert (against, est, state) in get, (against, est, state)

# The target: the reference smoothed without delay (zero lag against the truth).
sys.path.insert(0, os.path.dirname(script))
import velest_eval as ve  # noqa: E402
tgt, _ = ve.read_table(os.path.join(out, "synthetic.target.csv"))
ref, _ = ve.read_table(os.path.join(out, "synthetic.reference.csv"))
truth, _ = ve.read_table(os.path.join(work, "synthetic.truth.csv"))
assert len(tgt["t_s"]) == len(ref["t_s"]) == len(truth["t_s"])
assert np.std(np.diff(tgt["ay_m_s2"])) < np.std(np.diff(ref["ay_m_s2"])), "target is not smoother"
lag = [np.mean((np.roll(tgt["vx_m_s"], k) - truth["vx_m_s"])[400:-400] ** 2) for k in range(-10, 11)]
assert int(np.argmin(lag)) - 10 == 0, "target is delayed: %s" % lag
# A constant is unchanged by the smoothing, at the ends too.
assert np.allclose(ve.gaussian_smooth(np.full(50, 3.0), 5.0), 3.0)

md = open(os.path.join(out, "table.md")).read()
assert "NEES mean" in md and "wheel UKF" in md
for p in ("vy_lap", "vy_error_map", "launch_vx", "high_sideslip_vy", "imu_freeze_ay", "bias_calibration"):
    assert os.path.getsize(os.path.join(out, "plots", p + ".png")) > 10000, p
print("eval_script_test: ok")
