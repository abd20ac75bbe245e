#!/usr/bin/env python3
"""velest_eval.py's calibration figures on drives with known errors and stds: the share within 1 and 2 std
(coverage_table), and the same by predicted std (binned_calibration: RMV against RMSE per group, ENCE), for a
calibrated estimator, one whose std is twice its error's, and one whose std follows its error's at half the
range (small stds too wide, large ones too narrow: what coverage alone does not show, ENCE does).

  eval_calibration_test.py        (exit 0: ok)
"""
import io
import sys
from contextlib import redirect_stdout

import numpy as np

from eval_checks import check, failures, ve


rng = np.random.default_rng(7)
N = 40000
t = np.arange(N) * 0.005
truth = {"t_s": t, "vx_m_s": 15.0 + np.sin(t), "vy_m_s": 0.3 * np.sin(0.5 * t)}
sd = np.exp(rng.uniform(np.log(0.01), np.log(0.2), N))  # stds over a 20x range
err = rng.standard_normal(N) * sd


def estimator(std):
    return {"t_s": t, "vx_m_s": truth["vx_m_s"] + err, "vy_m_s": truth["vy_m_s"] + err, "vx_std": std,
            "vy_std": std}


squeezed = np.sqrt(sd * np.sqrt(np.mean(sd ** 2)))  # follows the error's std over half its (log) range
drives = [{"truth": truth, "good": estimator(sd), "wide": estimator(2.0 * sd), "squeezed": estimator(squeezed)}]
# the first second is the warm-up: an error there must not count
drives[0]["good"]["vy_m_s"] = drives[0]["good"]["vy_m_s"].copy()
drives[0]["good"]["vy_m_s"][:100] += 100.0

cov = ve.coverage_table(drives, ["good", "wide", "squeezed"], warmup_s=1.0)
w1, w2, share = cov["good"]["vy"]
check(abs(w1 - ve.GAUSS_1) < 0.01 and abs(w2 - ve.GAUSS_2) < 0.005, "calibrated: %.3f / %.3f within 1 / 2 std" % (w1, w2))
check(abs(share - 1.0) < 1e-12, "every step after the warm-up has a std")
w1, w2, _ = cov["wide"]["vx"]
check(abs(w1 - 0.9545) < 0.01 and abs(w2 - 0.99994) < 0.001, "std twice the error's: %.3f / %.3f" % (w1, w2))

e, s, _ = ve.errors_with_std(drives, "good", "vy_m_s", 1.0)
check(len(e) == N - 200 and np.all(np.abs(e) < 10.0), "errors_with_std leaves out the warm-up (%d steps)" % len(e))
rows, ence = ve.binned_calibration(e, s)
check(len(rows) == 5, "5 groups")
check(all(r[0] <= r[1] for r in rows) and all(a[1] <= b[0] for a, b in zip(rows, rows[1:])),
      "groups ordered by std, not overlapping")
check(all(abs(rmse / rmv - 1.0) < 0.05 for _, _, rmv, rmse, _ in rows) and ence < 0.04,
      "calibrated: RMSE = RMV in every group (ENCE %.3f)" % ence)
rows, ence = ve.binned_calibration(*ve.errors_with_std(drives, "wide", "vx_m_s", 1.0)[:2])
check(all(abs(rmse / rmv - 0.5) < 0.03 for _, _, rmv, rmse, _ in rows) and abs(ence - 0.5) < 0.03,
      "std twice the error's: RMSE = RMV / 2 in every group (ENCE %.3f)" % ence)
w1, w2, _ = cov["squeezed"]["vy"]
rows, ence = ve.binned_calibration(*ve.errors_with_std(drives, "squeezed", "vy_m_s", 1.0)[:2])
check(rows[0][3] < 0.8 * rows[0][2] and rows[-1][3] > 1.2 * rows[-1][2] and ence > 0.2,
      "squeezed std: coverage %.3f / %.3f, the smallest stds' group RMSE / RMV %.2f, the largest's %.2f, ENCE %.2f"
      % (w1, w2, rows[0][3] / rows[0][2], rows[-1][3] / rows[-1][2], ence))
rows, ence = ve.binned_calibration(np.zeros(3), np.ones(3))
check(rows == [] and np.isnan(ence) and ve.binned_calibration(None, None)[0] == [], "fewer steps than groups: none")

# the table's section and csv rows: one block per estimator and state, each group a row
csv_rows = []
with redirect_stdout(io.StringIO()):
    lines = ve.calibration_bin_lines(drives, ["good", "squeezed"], 1.0, csv_rows)
check(sum(line.startswith("| | ") and "ENCE" in line for line in lines) == 4 and len(csv_rows) == 20,
      "calibration_bin_lines: 4 blocks, %d csv rows" % len(csv_rows))
check(ve.calibration_bin_lines(drives, ["missing"], 1.0, []) == [], "an estimator without a std: no section")

if failures:
    print("%d failed" % len(failures))
    sys.exit(1)
print("all ok")
