#!/usr/bin/python3
"""Per-drive and pooled vx/vy RMSE against ground truth of the fused output, --output gru, --output mkf and
vy = 0, from the CSVs tools/eval/fusion_eval.sh writes; flags the drives where fused is more than 10% worse
than the better of network and MKF (the issue's per-drive target).

    /usr/bin/python3 tools/eval/fusion_drives.py OUT_DIR DRIVE.log ...
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import velest_eval as ve  # noqa: E402

WARMUP_S = 1.0


def errors(out, name, truth, mode, col):
    path = os.path.join(out, "%s.%s.csv" % (name, mode))
    if not os.path.exists(path):
        return None
    est, _ = ve.read_table(path)
    xa, xb = ve.aligned(truth, est)
    keep = truth["t_s"][xa] >= WARMUP_S
    e = est[col][xb][keep] - truth[col][xa][keep]
    return e[np.isfinite(e)]


def main():
    out, logs = sys.argv[1], sys.argv[2:]
    modes = ["fused", "gru", "mkf", "zero"]
    pooled = {(m, c): [] for m in modes for c in ("vx_m_s", "vy_m_s")}
    lines = ["| drive | " + " | ".join("%s vx | %s vy" % (m, m) for m in modes) + " | fused vy / best(gru, mkf) |",
             "|---|" + "---|---|" * len(modes) + "---|"]
    worse = []
    for log in logs:
        base = log[:-4]
        name = os.path.basename(base)
        truth, _ = ve.read_table(base + ".truth.csv")
        cells, r = [], {}
        for m in modes:
            for c in ("vx_m_s", "vy_m_s"):
                e = errors(out, name, truth, m, c)
                if e is None or not len(e):
                    cells.append("")
                    continue
                pooled[(m, c)].append(e)
                r[(m, c)] = float(np.sqrt(np.mean(e ** 2)))
                cells.append("%.3f" % r[(m, c)])
        ratio = ""
        if all((m, "vy_m_s") in r for m in ("fused", "gru", "mkf")):
            q = r[("fused", "vy_m_s")] / min(r[("gru", "vy_m_s")], r[("mkf", "vy_m_s")])
            ratio = "%.2f%s" % (q, " **> 1.10**" if q > 1.10 else "")
            if q > 1.10:
                worse.append(name)
        lines.append("| %s | " % name + " | ".join(cells) + " | %s |" % ratio)
    cells = []
    for m in modes:
        for c in ("vx_m_s", "vy_m_s"):
            e = pooled[(m, c)]
            cells.append("**%.3f**" % float(np.sqrt(np.mean(np.concatenate(e) ** 2))) if e else "")
    lines.append("| pooled (%d drives) | " % len(logs) + " | ".join(cells) + " | |")
    lines += ["", "RMSE against ground truth (m/s), first %.0f s excluded; zero = vy 0 "
              "(no vx). Drives where fused vy is more than 10%% worse than the better of gru and mkf: %s" %
              (WARMUP_S, ", ".join(worse) if worse else "none")]
    print("\n".join(lines))


if __name__ == "__main__":
    main()
