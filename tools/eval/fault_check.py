#!/usr/bin/python3
"""The fault drives' figures for the fused output (tools/eval/fusion_eval.sh's CSVs): for each faulted drive
<base>_<fault> beside <base>_clean, fused vx and vy RMSE against ground truth and their ratio to the clean
drive's; and over every drive, the steps at which a state is flagged valid with an error above 3 of its
standard deviations (the issue's "no state valid with an error above 3 std", from 1 s on).

    /usr/bin/python3 tools/eval/fault_check.py OUT_DIR DRIVE.log ... [--mode fused]
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import velest_eval as ve  # noqa: E402

STATES = [("vx", "vx_m_s", 0), ("vy", "vy_m_s", 1), ("yaw rate", "yaw_rate_rad_s", 2), ("ax", "ax_m_s2", 3),
          ("ay", "ay_m_s2", 4)]


def main():
    args = sys.argv[1:]
    mode = "fused"
    if "--mode" in args:
        i = args.index("--mode")
        mode = args[i + 1]
        del args[i:i + 2]
    out, logs = args[0], args[1:]
    rmse, bad = {}, {}
    for log in logs:
        base = log[:-4]
        name = os.path.basename(base)
        t, _ = ve.read_table(base + ".truth.csv")
        e, _ = ve.read_table(os.path.join(out, "%s.%s.csv" % (name, mode)))
        xa, xb = ve.aligned(t, e)
        keep = t["t_s"][xa] >= 1.0
        valid = e["valid"][xb][keep].astype(np.int64)
        r, b = {}, {}
        for label, col, bit in STATES:
            err = e[col][xb][keep] - t[col][xa][keep]
            sd = e[ve.STD_COLS[col]][xb][keep]
            if label in ("vx", "vy"):
                r[label] = float(np.sqrt(np.nanmean(err ** 2)))
            v = (valid >> bit) & 1 == 1
            over = v & np.isfinite(err) & (np.abs(err) > 3 * sd)
            b[label] = (int(over.sum()), int(v.sum()), float(np.abs(err[v]).max()) if v.any() else 0.0)
        rmse[name], bad[name] = r, b
    lines = ["| drive | %s vx | %s vy | vx / clean | vy / clean |" % (mode, mode), "|---|---|---|---|---|"]
    for name, r in rmse.items():
        base = name.rsplit("_", 1)[0]
        clean = rmse.get(base + "_clean")
        ratio = ["%.2f" % (r[k] / clean[k]) if clean and name != base + "_clean" else "" for k in ("vx", "vy")]
        lines.append("| %s | %.3f | %.3f | %s | %s |" % (name, r["vx"], r["vy"], ratio[0], ratio[1]))
    lines += ["", "Steps flagged valid with |error| > 3 std (valid steps, largest |error| among them):", "",
              "| drive | " + " | ".join(l for l, _, _ in STATES) + " |", "|---|" + "---|" * len(STATES)]
    for name, b in bad.items():
        lines.append("| %s | " % name + " | ".join("%d of %d (max %.2f)" % b[l] for l, _, _ in STATES) + " |")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
