#!/usr/bin/python3
"""Per-drive and pooled vx/vy RMSE against ground truth of the fused output, --output gru, --output mkf and
vy = 0, from the CSVs tools/eval/fusion_eval.sh writes; flags the drives where fused is more than 10% worse
than the better of network and MKF (the issue's per-drive target); and, pooled, what any combination of the
network's and the MKF's estimates could give (headroom()).

    /usr/bin/python3 tools/eval/fusion_drives.py OUT_DIR DRIVE.log ...
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import velest_eval as ve  # noqa: E402

WARMUP_S = 1.0
COLS = ("vx_m_s", "vy_m_s")


def step_errors(out, name, truth, mode):
    """{column: the estimate's error at each ground-truth step after the warm-up (NaN where it has none)} for vx
    and vy, or None without the mode's CSV."""
    path = os.path.join(out, "%s.%s.csv" % (name, mode))
    if not os.path.exists(path):
        return None
    est, _ = ve.read_table(path)
    xa, xb = ve.aligned(truth, est)
    res = {}
    for col in COLS:
        e = np.full(len(truth["t_s"]), np.nan)
        e[xa] = est[col][xb] - truth[col][xa]
        res[col] = e[truth["t_s"] >= WARMUP_S]
    return res


def headroom(a, b):
    """Two estimators' errors at the same steps (NaN-free): their RMSEs, the correlation of the errors, the best
    constant blend (1 - w) a + w b in hindsight (w and its RMSE: what no fixed weighting can beat) and the RMSE
    that two unbiased estimates with independent errors of those RMSEs would fuse to, 1 / sqrt(1/ra^2 + 1/rb^2).
    A fusion whose weights follow the driving (the filter's) can beat the blend, and where the errors' sizes
    change with the driving, the independent figure too; that figure is the scale of what a second estimate of
    b's accuracy can add to a."""
    saa, sbb, sab = float(np.mean(a * a)), float(np.mean(b * b)), float(np.mean(a * b))
    den = saa + sbb - 2.0 * sab
    w = min(max((saa - sab) / den, 0.0), 1.0) if den > 0.0 else 0.0
    blend = float(np.sqrt(max((1 - w) ** 2 * saa + 2 * w * (1 - w) * sab + w * w * sbb, 0.0)))
    ra, rb = np.sqrt(saa), np.sqrt(sbb)
    return {"rmse_a": ra, "rmse_b": rb, "corr": sab / (ra * rb) if ra > 0 and rb > 0 else float("nan"),
            "w": w, "blend": blend, "independent": 1.0 / np.sqrt(1.0 / saa + 1.0 / sbb) if saa > 0 and sbb > 0
            else 0.0}


def main():
    out, logs = sys.argv[1], sys.argv[2:]
    modes = ["fused", "gru", "mkf", "zero"]
    pooled = {(m, c): [] for m in modes for c in COLS}
    pairs = {c: [] for c in COLS}  # (fused, gru, mkf) errors at the steps all three have
    lines = ["| drive | " + " | ".join("%s vx | %s vy" % (m, m) for m in modes) + " | fused vy / best(gru, mkf) |",
             "|---|" + "---|---|" * len(modes) + "---|"]
    worse = []
    for log in logs:
        base = log[:-4]
        name = os.path.basename(base)
        truth, _ = ve.read_table(base + ".truth.csv")
        cells, r = [], {}
        steps = {m: step_errors(out, name, truth, m) for m in modes}
        for m in modes:
            for c in COLS:
                e = None if steps[m] is None else steps[m][c][np.isfinite(steps[m][c])]
                if e is None or not len(e):
                    cells.append("")
                    continue
                pooled[(m, c)].append(e)
                r[(m, c)] = float(np.sqrt(np.mean(e ** 2)))
                cells.append("%.3f" % r[(m, c)])
        if all(steps[m] is not None for m in ("fused", "gru", "mkf")):
            for c in COLS:
                e3 = [steps[m][c] for m in ("fused", "gru", "mkf")]
                ok = np.isfinite(e3[0]) & np.isfinite(e3[1]) & np.isfinite(e3[2])
                pairs[c].append(np.stack([e[ok] for e in e3]))
        ratio = ""
        if all((m, "vy_m_s") in r for m in ("fused", "gru", "mkf")):
            q = r[("fused", "vy_m_s")] / min(r[("gru", "vy_m_s")], r[("mkf", "vy_m_s")])
            ratio = "%.2f%s" % (q, " **> 1.10**" if q > 1.10 else "")
            if q > 1.10:
                worse.append(name)
        lines.append("| %s | " % name + " | ".join(cells) + " | %s |" % ratio)
    cells = []
    for m in modes:
        for c in COLS:
            e = pooled[(m, c)]
            cells.append("**%.3f**" % float(np.sqrt(np.mean(np.concatenate(e) ** 2))) if e else "")
    lines.append("| pooled (%d drives) | " % len(logs) + " | ".join(cells) + " | |")
    lines += ["", "RMSE against ground truth (m/s), first %.0f s excluded; zero = vy 0 "
              "(no vx). Drives where fused vy is more than 10%% worse than the better of gru and mkf: %s" %
              (WARMUP_S, ", ".join(worse) if worse else "none")]
    for c, label in (("vx_m_s", "vx"), ("vy_m_s", "vy")):
        if not pairs[c]:
            continue
        f, g, m = np.concatenate(pairs[c], axis=1)
        h = headroom(g, m)
        rf = float(np.sqrt(np.mean(f * f)))
        lines += ["", "Pooled %s at the %d steps all three have: gru %.4f, mkf %.4f, their errors' correlation %.2f; "
                  "the best constant blend %.4f (w_mkf %.2f), two independent estimates of those RMSEs %.4f; "
                  "fused %.4f, %.1f%% below gru." % (label, len(g), h["rmse_a"], h["rmse_b"], h["corr"], h["blend"],
                                                      h["w"], h["independent"], rf, 100 * (1 - rf / h["rmse_a"]))]
    print("\n".join(lines))


if __name__ == "__main__":
    main()
