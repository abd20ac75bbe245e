#!/usr/bin/env python3
"""velest_eval.py on time-range splits (tools/import/splits.py's manifests):
two split configs share one folder of drives, each with its own manifest
(--manifest picks one), and a range that starts inside a drive loses its
first --warmup-s seconds as a drive's start does.

  eval_ranges_test.py        (exit 0: ok)
"""
import argparse
import os
import sys
import tempfile

import numpy as np

from eval_checks import check, failures, ve


def main():
    with tempfile.TemporaryDirectory() as d:
        t = np.arange(0, 30, 0.005)
        for name in ("drive_a", "drive_b"):
            open(os.path.join(d, name + ".log"), "w").close()
            with open(os.path.join(d, name + ".truth.csv"), "w") as f:
                f.write("# t0_unix_s: 1780308000.0\nt_s,vx_m_s\n")
                f.writelines("%.3f,%.3f\n" % (x, 10 + 0.1 * x) for x in t)
        # two split configs over the same drives (as splits.py writes them)
        with open(os.path.join(d, "manifest.cut.csv"), "w") as f:
            f.write("drive,split,start_s,end_s\ndrive_a,train,0,20\ndrive_a,test,20,\ndrive_b,train,0,\n")
        with open(os.path.join(d, "manifest.whole.csv"), "w") as f:
            f.write("drive,split,start_s,end_s\ndrive_a,train,0,\ndrive_b,test,0,\n")
        args = argparse.Namespace(dataset=d, split="test", logs=[], warmup_s=1.0, out=d)
        args.manifest = "manifest.cut.csv"
        drives = ve.drives_of(args)
        check([n for n, _, _ in drives] == ["drive_a"], "--manifest manifest.cut.csv: the test split is drive_a's range")
        data = ve.load_drive(args, "drive_a", os.path.join(d, "drive_a.truth.csv"), [])
        first = float(data["truth"]["t_s"][0])
        check(abs(first - 21.0) < 1e-6, "a range from 20 s is scored from 21 s (1 s warm-up), first row %.3f s" % first)
        check(float(data["truth"]["t_s"][-1]) > 29.9, "the range runs to the drive's end")
        args = argparse.Namespace(dataset=d, split="test", logs=[], warmup_s=1.0, out=d, manifest="manifest.whole.csv")
        drives = ve.drives_of(args)
        check([n for n, _, _ in drives] == ["drive_b"], "--manifest manifest.whole.csv: the test split is drive_b")
        check(not args.ranges, "a whole drive has no range (its warm-up is the drive's own, t_s >= 1 s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
