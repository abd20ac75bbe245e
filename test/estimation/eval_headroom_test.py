#!/usr/bin/env python3
"""fusion_drives.py's headroom(): on errors of known RMSE and correlation, the correlation, the best constant
blend (against a search over the weight) and the independent-errors figure.

  eval_headroom_test.py        (exit 0: ok)
"""
import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "tools" / "eval"))
import fusion_drives as fd  # noqa: E402

from eval_checks import check, failures  # noqa: E402

rng = np.random.default_rng(11)
N = 200000
u, v = rng.standard_normal(N), rng.standard_normal(N)
for rho, sb in ((0.0, 3.0), (0.25, 3.0), (0.6, 1.5), (-0.5, 2.0)):
    a = 0.05 * u
    b = 0.05 * sb * (rho * u + np.sqrt(1 - rho ** 2) * v)
    h = fd.headroom(a, b)
    ws = np.linspace(0.0, 1.0, 2001)
    searched = min(np.sqrt(np.mean(((1 - w) * a + w * b) ** 2)) for w in ws)
    check(abs(h["corr"] - rho) < 0.01, "rho %.2f: correlation %.3f" % (rho, h["corr"]))
    check(abs(h["blend"] - searched) < 1e-6 * searched + 1e-9 and h["blend"] <= min(h["rmse_a"], h["rmse_b"]) + 1e-12,
          "rho %.2f: best blend %.5f (w %.3f) = a search's %.5f, no worse than either" % (rho, h["blend"], h["w"], searched))
    indep = 1.0 / np.sqrt(1.0 / np.mean(a * a) + 1.0 / np.mean(b * b))
    check(abs(h["independent"] - indep) < 1e-12, "rho %.2f: independent figure %.5f" % (rho, h["independent"]))
    if rho == 0.0:
        check(abs(h["blend"] / h["independent"] - 1.0) < 0.01, "independent errors: the blend reaches it")
    if rho > 0.0:
        check(h["blend"] > h["independent"], "rho %.2f > 0: the blend stays above the independent figure" % rho)
# the second one no better than the first and correlated past ra / rb: no weight on it at all
a = 0.05 * u
h = fd.headroom(a, 2.0 * a + 0.01 * v)
check(h["w"] == 0.0 and abs(h["blend"] - h["rmse_a"]) < 1e-12, "a correlated, worse second estimate: weight 0 (w %.3f)" % h["w"])
h = fd.headroom(np.zeros(10), np.zeros(10))
check(h["w"] == 0.0 and h["blend"] == 0.0, "exact estimates: no division by zero")

if failures:
    print("%d check(s) failed" % len(failures))
    sys.exit(1)
print("all checks passed")
