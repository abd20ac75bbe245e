#!/usr/bin/env python3
"""velest_eval.py benchmark on a synthetic benchmark folder with known errors: per-group pooled RMSE of
each estimator, vy = 0 beside it, the ratio, the worst drive against vy = 0, the first --warmup-s
seconds excluded, and --by splitting the drives by a meta [variation] value.

  eval_benchmark_test.py        (exit 0: ok)
"""
import argparse
import csv
import io
import math
import os
import sys
import tempfile
from contextlib import redirect_stdout

import numpy as np

from eval_checks import check, failures, ve


# drive: (group, true vy amplitude, estimator vy error, mass_scale)
DRIVES = {"bench_a_1": ("a", 0.5, 0.05, 0.95), "bench_a_2": ("a", 0.3, 0.10, 1.05),
          "bench_b_1": ("b", 0.2, 0.30, 1.00)}


def write_drive(d, name, amp, err, mass):
    t = np.arange(0, 20, 0.005)
    vy = amp * math.sqrt(2) * np.sin(2 * np.pi * 0.5 * t)  # RMS amp over whole periods
    open(os.path.join(d, name + ".log"), "w").close()
    with open(os.path.join(d, name + ".truth.csv"), "w") as f:
        f.write("# t0_unix_s: 1780308000.0\nt_s,vx_m_s,vy_m_s,yaw_rate_rad_s,ax_m_s2,ay_m_s2\n")
        f.writelines("%.3f,10,%.9f,0,0,0\n" % (x, y) for x, y in zip(t, vy))
    with open(os.path.join(d, name + ".meta.toml"), "w") as f:
        f.write('name = "%s"\nambient_C = 30\n\n[variation]\nseed = 1\nmass_scale = %.3f\n' % (name, mass))
    # the estimator: vy off by a constant err from 1 s on, wildly off in the first second (excluded)
    with open(os.path.join(d, name + ".est.csv"), "w") as f:
        f.write("t_s,vx_m_s,vy_m_s,yaw_rate_rad_s,ax_m_s2,ay_m_s2\n")
        f.writelines("%.3f,10.1,%.9f,0,0,0\n" % (x, y + (err if x >= 1.0 else 50.0)) for x, y in zip(t, vy))


def main():
    with tempfile.TemporaryDirectory() as d:
        with open(os.path.join(d, "manifest.csv"), "w") as f:
            f.write("# velest-sim benchmark\ndrive,split,group\n")
            f.writelines("%s,benchmark,%s\n" % (n, g) for n, (g, _, _, _) in DRIVES.items())
        for n, (_, amp, err, mass) in DRIVES.items():
            write_drive(d, n, amp, err, mass)
        args = argparse.Namespace(dataset=d, out=d, warmup_s=1.0, by="mass_scale")
        with redirect_stdout(io.StringIO()):
            ve.cmd_benchmark(args, [("net", "est")])
        rows = {(r["group"], r["estimator"]): r for r in csv.DictReader(open(os.path.join(d, "benchmark.csv")))}
        a = rows[("a", "net")]
        check(abs(float(a["vy_m_s"]) - math.sqrt((0.05 ** 2 + 0.10 ** 2) / 2)) < 1e-5,
              "group a: vy RMSE pooled over its drives (%s), the first second excluded" % a["vy_m_s"])
        zero_a = math.sqrt((0.5 ** 2 + 0.3 ** 2) / 2)
        check(abs(float(a["zero_vy"]) - zero_a) < 2e-3, "group a: vy = 0 RMSE %s (expected %.4f)" % (a["zero_vy"], zero_a))
        check(abs(float(a["vx_m_s"]) - 0.1) < 1e-9, "group a: vx RMSE %s" % a["vx_m_s"])
        check(a["worst_drive"] == "bench_a_2" and abs(float(a["worst_vy_over_zero"]) - 0.10 / 0.3) < 2e-3,
              "group a: the worst drive against vy = 0 is bench_a_2 (%s, %s)" % (a["worst_drive"],
                                                                                 a["worst_vy_over_zero"]))
        b = rows[("b", "net")]
        check(float(b["worst_vy_over_zero"]) > 1.0, "group b: a drive worse than vy = 0 shows (%s)"
              % b["worst_vy_over_zero"])
        check(int(rows[("all", "net")]["drives"]) == 3, "the 'all' row pools every drive")
        low = [r for k, r in rows.items() if k[0].startswith("mass_scale 0.95")]
        check(len(low) == 1 and low[0]["worst_drive"] == "bench_a_1", "--by mass_scale: the lightest third is bench_a_1")
        check(os.path.exists(os.path.join(d, "benchmark.md")), "benchmark.md written")
        # a manifest without groups is an error that says so
        with open(os.path.join(d, "manifest.csv"), "w") as f:
            f.write("drive,split\nbench_a_1,test\n")
        try:
            ve.cmd_benchmark(argparse.Namespace(dataset=d, out=d, warmup_s=1.0, by=None), [("net", "est")])
            check(False, "a manifest without a group column is refused")
        except SystemExit as e:
            check("no group column" in str(e), "a manifest without a group column is refused: %s" % e)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
