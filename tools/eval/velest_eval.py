#!/usr/bin/python3
"""velest evaluation: the reference-target pipeline and the paper's Table III.

Subcommands (all read the simulator's drives: <name>.log + <name>.truth.csv):
  run      run the MKF in baseline and reference mode over drives (velest-eval-run) -> <out>/<name>.<mode>.csv
  targets  reference MKF + non-causal Gaussian moving average -> <out>/<name>.target.csv (200 Hz, the network's target)
  table    Table III layout (RMSE and % error of vx, vy, yaw rate, ay, ax) against ground truth and against the
           reference target, Markdown + CSV, plus NEES/NIS consistency of the MKF against ground truth, and the
           calibration of every estimator that gives a standard deviation (baseline and reference MKF: the
           covariance; a velest replay CSV: its vx_std.. columns, i.e. the network's own for --output gru and
           the fused filter's for --output fused): the share of errors against ground truth within 1 and 2
           standard deviations (a Gaussian: 68.3% and 95.4%) -> coverage.csv, and for vx and vy the same
           by predicted std (5 groups of equal step count: RMV against RMSE, ENCE) -> calibration_bins.csv
  plots    the paper's figures: vy over a lap, vy error along the track, launch, high sideslip, IMU freeze,
           standstill bias calibration; and the reliability diagram of vx and vy (expected against observed
           coverage of the central intervals, every estimator with a standard deviation)
  baselines  simple non-learned estimators from the drive's own signals (velest-features at 200 Hz):
           <out>/<name>.kinematic.csv (vx = mean wheel speed x rolling radius, vy = kinematic single-track
           vy = vx lr tan(delta) / (lf + lr), yaw rate = IMU1 yaw rate; lf, lr, radii from the car file) and
           <out>/<name>.zero.csv (vy = 0 only); the table shows them beside the networks
  all      run + targets + baselines + table + plots
  benchmark  the held-out benchmark (velest-sim benchmark --out D; tools/eval/benchmark.sh): per group of its
           manifest, RMSE against ground truth of every state of every --estimator (<out>/<name>.<SUFFIX>.csv)
           and of the MKF runs present, vy = 0 beside them, and the worst drive against vy = 0
           -> <out>/benchmark.md, benchmark.csv; --by FIELD adds the drives split in three by a meta value
           (e.g. mass_scale of the drive's [variation], or ambient_C)

% error = 100 * RMSE / max|comparison signal| over the evaluated rows (the paper's normalised error;
its Table III matches RMSE / ~15 m/s for vx and ay and RMSE / ~1.5 for vy and yaw rate).
The first --warmup-s seconds of every drive, and of every time range a split takes from a drive, are
excluded (the paper ignores the first 200 RNN outputs).
"""
import argparse
import csv
import math
import os
import subprocess
import sys

import numpy as np

STATES = [("vx", "vx_m_s", "m/s"), ("vy", "vy_m_s", "m/s"), ("yaw rate", "yaw_rate_rad_s", "rad/s"),
          ("ay", "ay_m_s2", "m/s^2"), ("ax", "ax_m_s2", "m/s^2")]
STATE_COLS = ["vx_m_s", "vy_m_s", "yaw_rate_rad_s", "ax_m_s2", "ay_m_s2"]  # the MKF's state order
P_COLS = [["p_vx_vx", "p_vx_vy", "p_vx_r", "p_vx_ax", "p_vx_ay"],
          [None, "p_vy_vy", "p_vy_r", "p_vy_ax", "p_vy_ay"],
          [None, None, "p_r_r", "p_r_ax", "p_r_ay"],
          [None, None, None, "p_ax_ax", "p_ax_ay"],
          [None, None, None, None, "p_ay_ay"]]
NIS = [("IMU1 yaw rate", "nis_imu1_yaw", 1), ("IMU2 yaw rate", "nis_imu2_yaw", 1), ("IMU1 accel", "nis_imu1_acc", 2),
       ("IMU2 accel", "nis_imu2_acc", 2), ("wheel UKF", "nis_wheel", 2), ("optical", "nis_optical", 2),
       ("GNSS", "nis_gnss", 2)]
MODES = ["baseline", "paper", "reference"]
# velest-eval-run's arguments per mode: baseline = the app's default MKF (the single-track model), paper =
# Srinivasan et al.'s baseline MKF bit for bit ([mkf] model = "paper"), reference = the paper's MKF with
# the optical and GNSS sensors (the target pipeline's, unchanged).
RUNNER_ARGS = {"baseline": ["--mode", "baseline"], "paper": ["--mode", "baseline", "--model", "paper"],
               "reference": ["--mode", "reference"]}
MODE_NOTE = ("`baseline`: velest's default MKF ([mkf] model = \"single_track\"); `paper`: the paper's baseline MKF "
             "([mkf] model = \"paper\"), the paper's Table III baseline; `reference`: the paper's MKF with the "
             "optical and GNSS velocity sensors.")


# ----------------------------------------------------------------------------------------------- files
def read_table(path):
    """A CSV with '#' comment lines: (dict of column -> np.array (float, or str where not numeric), comments)."""
    comments, rows, header = [], [], None
    with open(path, newline="") as f:
        for line in f:
            if line.startswith("#"):
                comments.append(line[1:].strip())
                continue
            if header is None:
                header = line.strip().split(",")
                continue
            rows.append(line.rstrip("\n").split(","))
    cols = {}
    for i, name in enumerate(header):
        vals = [r[i] if i < len(r) else "" for r in rows]
        try:
            cols[name] = np.array([float(v) if v != "" else np.nan for v in vals])
        except ValueError:
            cols[name] = np.array(vals, dtype=object)
    return cols, comments


def comments_of(path):
    """The leading '#' comment lines of a CSV (without reading the rest)."""
    out = []
    with open(path) as f:
        for line in f:
            if not line.startswith("#"):
                break
            out.append(line[1:].strip())
    return out


def write_table(path, cols, order, comments=()):
    with open(path, "w") as f:
        for c in comments:
            f.write("# " + c + "\n")
        f.write(",".join(order) + "\n")
        n = len(cols[order[0]])
        for k in range(n):
            f.write(",".join("%.6g" % cols[c][k] for c in order) + "\n")


def drives_of(args):
    """[(name, log, truth)] from --dataset/--split (manifest.csv or <split>/ folder) and/or explicit logs."""
    out = []
    args.ranges = {}  # drive -> [(start_s, end_s)]: a split that is a time range of the drive (tools/import/splits.py)
    if args.dataset:
        manifest = os.path.join(args.dataset, getattr(args, "manifest", None) or "manifest.csv")
        if getattr(args, "manifest", None) and not os.path.exists(manifest):
            sys.exit("velest_eval: %s: no such manifest (tools/import/splits.py writes manifest.<config>.csv)"
                     % manifest)
        if os.path.exists(manifest):
            m, _ = read_table(manifest)
            starts = m.get("start_s", np.zeros(len(m["drive"])))
            ends = m.get("end_s", np.full(len(m["drive"]), np.nan))
            for name, split, s0, e0 in zip(m["drive"], m["split"], starts, ends):
                if args.split in ("all", split):
                    log = os.path.join(args.dataset, name + ".log")
                    if log not in out:
                        out.append(log)
                    if args.split != "all" and (s0 > 0 or np.isfinite(e0)):
                        args.ranges.setdefault(name, []).append((float(s0), float(e0) if np.isfinite(e0) else np.inf))
        else:
            d = os.path.join(args.dataset, args.split) if args.split != "all" else args.dataset
            out += sorted(os.path.join(d, f) for f in os.listdir(d) if f.endswith(".log"))
    out += args.logs or []
    drives = []
    for log in out:
        base = log[:-4] if log.endswith(".log") else log
        truth = base + ".truth.csv"
        if not os.path.exists(log) or not os.path.exists(truth):
            sys.exit("velest_eval: %s: needs %s and %s" % (base, log, truth))
        drives.append((os.path.basename(base), log, truth))
    if not drives:
        sys.exit("velest_eval: no drives (give --dataset DIR [--split test] or LOG files)")
    return drives


# ----------------------------------------------------------------------------------------------- run + targets
def cmd_run(args, drives):
    os.makedirs(args.out, exist_ok=True)
    for name, log, truth in drives:
        sensors = drive_meta(log).get("reference_sensors")
        for mode in MODES:
            if mode == "reference" and sensors is not None and not sensors:
                continue  # an imported drive without optical/GNSS: the reference MKF would be the baseline
            dst = os.path.join(args.out, "%s.%s.csv" % (name, mode))
            cmd = [args.runner] + RUNNER_ARGS[mode] + ["--truth", truth, "--out", dst, log]
            if args.config:
                cmd[1:1] = ["--config", args.config]
            r = subprocess.run(cmd, capture_output=True, text=True)
            if r.returncode != 0:
                sys.exit("velest_eval: %s failed: %s" % (" ".join(cmd), r.stderr.strip()))
            print(r.stderr.strip())


def gaussian_smooth(x, sigma_samples):
    """Non-causal Gaussian moving average (zero delay), truncated at 4 sigma, renormalised at the ends and over NaN."""
    half = int(math.ceil(4 * sigma_samples))
    k = np.exp(-0.5 * (np.arange(-half, half + 1) / sigma_samples) ** 2)
    valid = np.isfinite(x)
    num = np.convolve(np.where(valid, x, 0.0), k, mode="same")
    den = np.convolve(valid.astype(float), k, mode="same")
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 1e-9, num / den, np.nan)


def drive_meta(log):
    """<name>.meta.toml as a dict ({} when absent or unreadable)."""
    path = log[:-4] + ".meta.toml" if log.endswith(".log") else log + ".meta.toml"
    try:
        import tomllib
        with open(path, "rb") as f:
            return tomllib.load(f)
    except (OSError, ValueError, ImportError):
        return {}


def cmd_targets(args, drives):
    for name, log, _ in drives:
        sensors = drive_meta(log).get("reference_sensors")
        if sensors is not None and not sensors:
            # An imported drive without optical/GNSS columns: the reference MKF would be the baseline MKF.
            print("velest_eval: %s: no reference velocity sensors (meta reference_sensors = []): no target" % name)
            continue
        ref, _ = read_table(os.path.join(args.out, name + ".reference.csv"))
        cols = {"t_s": ref["t_s"]}
        for c in STATE_COLS:
            cols[c] = gaussian_smooth(ref[c], args.sigma_s / 0.005)
        dst = os.path.join(args.out, name + ".target.csv")
        write_table(dst, cols, ["t_s"] + STATE_COLS,
                    ["velest reference target of %s: reference-mode MKF (optical + GNSS) smoothed by a non-causal "
                     "Gaussian moving average, sigma %.3f s; 200 Hz grid from the truth file's t0" % (name, args.sigma_s)])
        print("velest_eval: wrote " + dst)


# ----------------------------------------------------------------------------------------------- baselines
BASELINES = {
    "kinematic": "vx = mean wheel speed x rolling radius; vy = vx lr tan(delta) / (lf + lr) (kinematic single "
                 "track, no tyre slip); yaw rate = IMU1 yaw rate; ax, ay: not estimated",
    "zero": "vy = 0 (the other states: not estimated)",
}


def read_car(path):
    """lf, lr (m) and the four rolling radii from a velest car file's [vehicle] table."""
    import tomllib
    with open(path, "rb") as f:
        v = tomllib.load(f)["vehicle"]
    lf = 0.5 * (v["wheel_fl_m"][0] + v["wheel_fr_m"][0])
    lr = -0.5 * (v["wheel_rl_m"][0] + v["wheel_rr_m"][0])
    return lf, lr, np.array(v["wheel_radius_m"], dtype=float)


def baseline_states(sig, lf, lr, radius):
    """{estimator: {state column: array}} from the held signals {name: array} (NaN where a signal is missing)."""
    n = len(next(iter(sig.values())))
    nan = np.full(n, np.nan)
    get = lambda k: sig.get(k, nan).astype(float)  # noqa: E731
    ws = np.stack([get("wheel_speed_" + w) * r for w, r in zip(("fl", "fr", "rl", "rr"), radius)])
    vx = np.mean(ws, axis=0)
    vy = vx * lr * np.tan(get("steering_angle")) / (lf + lr)
    return {"kinematic": {"vx_m_s": vx, "vy_m_s": vy, "yaw_rate_rad_s": get("imu1_yaw_rate"), "ax_m_s2": nan,
                          "ay_m_s2": nan},
            "zero": {"vx_m_s": nan, "vy_m_s": np.zeros(n), "yaw_rate_rad_s": nan, "ax_m_s2": nan, "ay_m_s2": nan}}


def cmd_baselines(args, drives):
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "train"))
    import velest_formats as vf
    car = args.config or os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "app", "config",
                                      "fs-car.toml")
    lf, lr, radius = read_car(car)
    os.makedirs(args.out, exist_ok=True)
    for name, log, truth in drives:
        feat = os.path.join(args.out, name + ".signals.vfeat")
        cmd = [args.features_tool, "--log", log, "--truth", truth, "--out", feat, "--rate-hz", "200"]
        if args.config:
            cmd += ["--car", args.config]
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            sys.exit("velest_eval: %s failed: %s" % (" ".join(cmd), r.stderr.strip()))
        t = vf.read_feature_file(feat)
        _, comments = read_table(truth)
        t0 = next((float(c.split(":", 1)[1]) for c in comments if c.startswith("t0_unix_s:")), t.t0_s)
        sig = {c: t.column(c) for c in t.columns if c in vf.SIGNALS}
        have = drive_meta(log).get("signals")
        if have is not None:  # an imported drive: signals it does not have are not zeros
            sig = {k: v for k, v in sig.items() if k in have}
        t_s = (t.t0_s - t0) + np.arange(len(t.data)) / t.sample_rate_hz
        for est, cols in baseline_states(sig, lf, lr, radius).items():
            dst = os.path.join(args.out, "%s.%s.csv" % (name, est))
            cols = dict(cols, t_s=t_s)
            write_table(dst, cols, ["t_s"] + STATE_COLS, ["velest baseline %s of %s: %s" % (est, name, BASELINES[est])])
            print("velest_eval: wrote " + dst)


# ----------------------------------------------------------------------------------------------- metrics
STD_COLS = {"vx_m_s": "vx_std", "vy_m_s": "vy_std", "yaw_rate_rad_s": "yaw_rate_std", "ax_m_s2": "ax_std",
            "ay_m_s2": "ay_std"}  # a velest replay CSV's standard deviations
COVERAGE_STATES = [("vx", "vx_m_s"), ("vy", "vy_m_s"), ("yaw rate", "yaw_rate_rad_s"), ("ax", "ax_m_s2"),
                   ("ay", "ay_m_s2")]
GAUSS_1, GAUSS_2 = 0.682689, 0.954500


def std_of(tab, col):
    """An estimator's standard deviation of a state: a replay CSV's <state>_std, else the MKF's sqrt(P_ii);
    None when it gives none. NaN rows: no standard deviation at that step."""
    if STD_COLS[col] in tab:
        return tab[STD_COLS[col]]
    i = STATE_COLS.index(col)
    pc = P_COLS[i][i]
    if pc in tab:
        return np.sqrt(np.maximum(tab[pc], 0.0))
    return None


def errors_with_std(drives_data, est, col, warmup_s):
    """The errors against ground truth over all drives at the steps with a finite, positive std, those stds,
    and the share of evaluated steps that had one; (None, None, 0) when the estimator gives no std for the
    state."""
    es, ss, n_all = [], [], 0
    for d in drives_data:
        if est not in d or "truth" not in d or col not in d["truth"] or col not in d[est]:
            continue
        a, b = d["truth"], d[est]
        sd = std_of(b, col)
        if sd is None:
            continue
        xa, xb = aligned(a, b)
        keep = a["t_s"][xa] >= warmup_s
        e = b[col][xb][keep] - a[col][xa][keep]
        s = sd[xb][keep]
        ok = np.isfinite(e)
        n_all += int(ok.sum())
        ok &= np.isfinite(s) & (s > 0)
        es.append(e[ok])
        ss.append(s[ok])
    if not es or n_all == 0:
        return None, None, 0.0
    e, s = np.concatenate(es), np.concatenate(ss)
    return e, s, len(e) / n_all


def normalised_errors(drives_data, est, col, warmup_s):
    """|error| / std against ground truth over all drives (steps with a finite, positive std), and the share
    of evaluated steps that had one; (None, 0) when the estimator gives no std for the state."""
    e, s, share = errors_with_std(drives_data, est, col, warmup_s)
    return (None, 0.0) if e is None else (np.abs(e) / s, share)


def binned_calibration(e, s, bins=5):
    """Calibration by the predicted std: the steps in `bins` groups of equal count by their std, each group's
    std range, RMV (root mean predicted variance), RMSE and share within 1 std; and ENCE, the mean over the
    groups of |RMV - RMSE| / RMV (0: every group's error as large as its std says). A calibrated estimator has
    RMSE = RMV in every group; coverage alone can be right on average while small stds are too wide and large
    ones too narrow. ([], nan) with fewer steps than groups."""
    if e is None or len(e) < bins:
        return [], float("nan")
    order = np.argsort(s, kind="stable")
    rows = []
    for idx in np.array_split(order, bins):
        ei, si = e[idx], s[idx]
        rows.append((float(si.min()), float(si.max()), float(np.sqrt(np.mean(si ** 2))),
                     float(np.sqrt(np.mean(ei ** 2))), float(np.mean(np.abs(ei) <= si))))
    ence = float(np.mean([abs(rmv - rmse) / rmv for _, _, rmv, rmse, _ in rows]))
    return rows, ence


CALIBRATION_BIN_STATES = [("vx", "vx_m_s"), ("vy", "vy_m_s")]


def calibration_bin_lines(drives_data, estimators, warmup_s, csv_rows):
    """table.md's section of binned_calibration for vx and vy of every estimator with a std; appends the
    rows of calibration_bins.csv to csv_rows."""
    lines = []
    for est in estimators:
        for label, col in CALIBRATION_BIN_STATES:
            e, s, _ = errors_with_std(drives_data, est, col, warmup_s)
            rows, ence = binned_calibration(e, s)
            if not rows:
                continue
            if not lines:
                lines = ["## Calibration by predicted standard deviation", "",
                         "The steps with a std in 5 groups of equal count by their std: each group's RMV (root mean "
                         "predicted variance) against its RMSE and share within 1 std (calibrated: RMSE = RMV, 68.3%); "
                         "ENCE: the mean of |RMV - RMSE| / RMV.", "",
                         "| estimator | state | std range | RMV | RMSE | within 1 std |", "|---|---|---|---|---|---|"]
            for k, (lo, hi, rmv, rmse, w1) in enumerate(rows):
                lines.append("| %s | %s | %.4g-%.4g | %.4f | %.4f | %.1f%% |" % (
                    est if k == 0 else "", label if k == 0 else "", lo, hi, rmv, rmse, 100 * w1))
                csv_rows.append([est, label, k, "%.6g" % lo, "%.6g" % hi, "%.6f" % rmv, "%.6f" % rmse, "%.4f" % w1])
            lines.append("| | %s ENCE | | | | %.3f |" % (label, ence))
    return lines + [""] if lines else []


def coverage_table(drives_data, estimators, warmup_s):
    """{estimator: {state: (within 1 std, within 2 std, share of steps with a std)}}"""
    out = {}
    for est in estimators:
        res = {}
        for label, col in COVERAGE_STATES:
            z, share = normalised_errors(drives_data, est, col, warmup_s)
            if z is not None and len(z):
                res[label] = (float(np.mean(z <= 1.0)), float(np.mean(z <= 2.0)), share)
        if res:
            out[est] = res
    return out


def coverage_lines(cov, warmup_s):
    lines = ["## Calibration of the standard deviations against ground truth", "",
             "Share of the errors within 1 and 2 of the estimator's own standard deviations (a calibrated "
             "Gaussian: 68.3%% and 95.4%%); steps: the share of the evaluated steps (first %.1f s excluded) at which "
             "the estimator gave one. Reliability diagram: plots/reliability.png." % warmup_s, "",
             "| estimator | " + " | ".join("%s 1 std | %s 2 std" % (l, l) for l, _ in COVERAGE_STATES) +
             " | steps |", "|---|" + "---|---|" * len(COVERAGE_STATES) + "---|"]
    for est, res in cov.items():
        cells = []
        for label, _ in COVERAGE_STATES:
            v = res.get(label)
            cells += ["%.1f%%" % (100 * v[0]), "%.1f%%" % (100 * v[1])] if v else ["", ""]
        share = max(v[2] for v in res.values())
        lines.append("| %s | " % est + " | ".join(cells) + " | %.1f%% |" % (100 * share))
    lines.append("")
    return lines

def aligned(a, b):
    """Rows of b matched to a's t_s (both on the 5 ms grid from the same t0)."""
    ia = np.round(a["t_s"] / 0.005).astype(np.int64)
    ib = np.round(b["t_s"] / 0.005).astype(np.int64)
    common, xa, xb = np.intersect1d(ia, ib, return_indices=True)
    return xa, xb


def load_drive(args, name, truth_path, extra):
    truth, _ = read_table(truth_path)
    d = {"truth": truth}
    for mode in MODES + ["target"] + [e for e, _ in extra]:
        path = os.path.join(args.out, "%s.%s.csv" % (name, mode))
        if mode in dict(extra):
            path = os.path.join(args.out, "%s.%s.csv" % (name, dict(extra)[mode]))
        if os.path.exists(path):
            d[mode], _ = read_table(path)
    ranges = getattr(args, "ranges", {}).get(name)
    if ranges:  # this split is only part of the drive: every series keeps the rows in its time ranges,
        # less the warm-up at each range's start (as at a drive's start: t_s >= warmup_s below)
        warmup = getattr(args, "warmup_s", 0.0)
        for k, tab in d.items():
            t = tab["t_s"]
            keep = np.zeros(len(t), dtype=bool)
            for s0, e0 in ranges:
                keep |= (t >= s0 + warmup - 1e-9) & (t < e0 - 1e-9)
            d[k] = {c: v[keep] for c, v in tab.items()}
    return d


def metric_table(drives_data, estimators, against, warmup_s):
    """{estimator: {state: (rmse, pct)}} over all drives, against 'truth' or 'target'."""
    out = {}
    for est in estimators:
        res = {}
        for label, col, _ in STATES:
            errs, refs = [], []
            for d in drives_data:
                if est not in d or against not in d:
                    continue
                a, b = d[against], d[est]
                if col not in a or col not in b:
                    continue  # e.g. an imported drive whose reference has only some states
                xa, xb = aligned(a, b)
                keep = a["t_s"][xa] >= warmup_s
                e = b[col][xb][keep] - a[col][xa][keep]
                r = a[col][xa][keep]
                ok = np.isfinite(e)
                errs.append(e[ok])
                refs.append(r[ok])
            if not errs or sum(len(e) for e in errs) == 0:
                continue
            e, r = np.concatenate(errs), np.concatenate(refs)
            rmse = float(np.sqrt(np.mean(e ** 2)))
            res[label] = (rmse, 100.0 * rmse / max(float(np.max(np.abs(r))), 1e-9))
        out[est] = res
    return out


def consistency(drives_data, mode, warmup_s):
    """NEES of the MKF against ground truth and NIS per update type."""
    nees, per_state = [], [[] for _ in STATE_COLS]
    nis = {c: [] for _, c, _ in NIS}
    for d in drives_data:
        if mode not in d:
            continue
        t, e_ = d["truth"], d[mode]
        if any(c not in t for c in STATE_COLS):
            continue  # an imported drive's reference covers only some states
        xa, xb = aligned(t, e_)
        keep = t["t_s"][xa] >= warmup_s
        xa, xb = xa[keep], xb[keep]
        err = np.stack([e_[c][xb] - t[c][xa] for c in STATE_COLS], axis=1)
        P = np.zeros((len(xb), 5, 5))
        for i in range(5):
            for j in range(i, 5):
                P[:, i, j] = P[:, j, i] = e_[P_COLS[i][j]][xb]
        ok = np.all(np.isfinite(err), axis=1) & np.all(np.isfinite(P.reshape(len(xb), -1)), axis=1)
        sol = np.linalg.solve(P[ok], err[ok][:, :, None])[:, :, 0]
        nees.append(np.sum(err[ok] * sol, axis=1))
        for i in range(5):
            per_state[i].append(err[ok][:, i] ** 2 / P[ok][:, i, i])
        for _, c, _ in NIS:
            v = e_[c][xb]
            nis[c].append(v[np.isfinite(v)])
    if not nees:
        return None
    nees = np.concatenate(nees)
    return {"nees_mean": float(np.mean(nees)), "nees_median": float(np.median(nees)),
            "nees_in95": float(np.mean((nees > 0.831) & (nees < 12.83))),
            "nes": [float(np.mean(np.concatenate(p))) for p in per_state],
            "nis": {c: (float(np.mean(np.concatenate(v))) if sum(len(x) for x in v) else float("nan"),
                        sum(len(x) for x in v),
                        float(np.mean(np.concatenate(v) > (10.828 if dof == 1 else 13.816)))
                        if sum(len(x) for x in v) else float("nan"))
                    for (_, c, dof), v in zip(NIS, [nis[c] for _, c, _ in NIS])}}


def with_baselines(args, drives, extra):
    """extra + the baselines whose files exist for some drive."""
    names = [e for e, _ in extra]
    found = [b for b in BASELINES if b not in names and
             any(os.path.exists(os.path.join(args.out, "%s.%s.csv" % (n, b))) for n, _, _ in drives)]
    return list(extra) + [(b, b) for b in found], found


def cmd_table(args, drives, extra):
    extra, baselines = with_baselines(args, drives, extra)
    data = [load_drive(args, n, t, extra) for n, _, t in drives]
    estimators = MODES + [e for e, _ in extra]
    lines = ["# velest evaluation: Table III layout", "",
             "Drives (%d, split `%s`): %s" % (len(drives), args.split, ", ".join(n for n, _, _ in drives)), "",
             "RMSE and %% error (100 RMSE / max|comparison|), first %.1f s of each drive excluded." % args.warmup_s, "",
             MODE_NOTE, ""]
    if getattr(args, "ranges", None):
        lines[-1:-1] = ["Time ranges of this split (the rest of those drives is another split's): " + ", ".join(
            "%s %s" % (n, " ".join("%g-%s s" % (s0, "end" if np.isinf(e0) else "%g" % e0) for s0, e0 in r))
            for n, r in args.ranges.items())]
    csv_rows = [["against", "estimator", "state", "unit", "rmse", "pct_error"]]
    imported = all(any(c.startswith("velest-import reference") for c in comments_of(t)) for _, _, t in drives)
    truth_title = ("against the imported reference (the reference columns of the team's logs, <drive>.truth.csv)"
                   if imported else "against ground truth")
    for against, title in (("truth", truth_title), ("target", "against the reference target")):
        tab = metric_table(data, [e for e in estimators if e != "target"], against, args.warmup_s)
        shown = [e for e in estimators if tab.get(e)]
        if not shown:
            continue
        lines += ["## " + title, "",
                  "| State | " + " | ".join("%s RMSE | %s %%Error" % (e, e) for e in shown) + " |",
                  "|---|" + "---|---|" * len(shown)]
        for label, _, unit in STATES:
            cells = []
            for e in shown:
                v = tab[e].get(label)
                cells += ["%.3f" % v[0], "%.2f" % v[1]] if v else ["", ""]
                if v:
                    csv_rows.append([against, e, label, unit, "%.5f" % v[0], "%.3f" % v[1]])
            if any(cells):  # a state no reference covers (an imported drive's) is left out
                lines.append("| %s (%s) | " % (label, unit) + " | ".join(cells) + " |")
        lines.append("")
    if baselines:
        lines += ["Non-learned baselines (an empty cell: the baseline does not estimate that state):", ""]
        lines += ["- `%s`: %s" % (b, BASELINES[b]) for b in baselines]
        lines.append("")
    cov = coverage_table(data, [e for e in estimators if e != "target"], args.warmup_s)
    if cov:
        lines += coverage_lines(cov, args.warmup_s)
        with open(os.path.join(args.out, "coverage.csv"), "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["estimator", "state", "within_1std", "within_2std", "steps_with_std"])
            for est, res in cov.items():
                for label, v in res.items():
                    w.writerow([est, label, "%.4f" % v[0], "%.4f" % v[1], "%.4f" % v[2]])
        bin_rows = [["estimator", "state", "group", "std_min", "std_max", "rmv", "rmse", "within_1std"]]
        lines += calibration_bin_lines(data, list(cov), args.warmup_s, bin_rows)
        with open(os.path.join(args.out, "calibration_bins.csv"), "w", newline="") as f:
            csv.writer(f).writerows(bin_rows)
    checks = {mode: consistency(data, mode, args.warmup_s) for mode in MODES}
    if any(c is not None for c in checks.values()):  # not for a reference without all five states
        lines += ["## MKF consistency against ground truth", "",
                  "NEES = e' P^-1 e over the 5 states (consistent: mean 5, 95% of steps in [0.83, 12.8]); "
                  "normalised error squared e_i^2 / P_ii per state (consistent: 1); "
                  "NIS per update (consistent: mean = measurement dimension).", ""]
    for mode in MODES:
        c = checks[mode]
        if c is None:
            continue
        lines += ["### %s MKF" % mode, "",
                  "NEES mean %.2f, median %.2f, in the 95%% interval %.1f%% of steps" %
                  (c["nees_mean"], c["nees_median"], 100 * c["nees_in95"]), "",
                  "| state | " + " | ".join(["vx", "vy", "yaw rate", "ax", "ay"]) + " |", "|---|" + "---|" * 5,
                  "| e^2/P | " + " | ".join("%.2f" % v for v in c["nes"]) + " |", "",
                  "| update | dof | updates | mean NIS | share above the 99.9% gate |", "|---|---|---|---|---|"]
        for (label, col, dof) in NIS:
            m, n, above = c["nis"][col]
            if n:
                lines.append("| %s | %d | %d | %.2f | %.2f%% |" % (label, dof, n, m, 100 * above))
        lines.append("")
    os.makedirs(args.out, exist_ok=True)
    md = os.path.join(args.out, "table.md")
    with open(md, "w") as f:
        f.write("\n".join(lines) + "\n")
    with open(os.path.join(args.out, "table.csv"), "w", newline="") as f:
        csv.writer(f).writerows(csv_rows)
    print("\n".join(lines))
    print("velest_eval: wrote %s and table.csv" % md)


# ----------------------------------------------------------------------------------------------- plots
def events(t):
    return t["event"] if "event" in t and t["event"].dtype == object else np.array([""] * len(t["t_s"]), dtype=object)


def has_event(t, word):
    return np.array([word in str(e) for e in events(t)])


def cmd_plots(args, drives, extra):
    """The figures; one whose columns a drive lacks (an imported drive's reference) is skipped with a message."""
    plots(args, drives, with_baselines(args, drives, extra)[0])


def plots(args, drives, extra):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    data = [(n, load_drive(args, n, t, extra)) for n, _, t in drives]
    pdir = os.path.join(args.out, "plots")
    os.makedirs(pdir, exist_ok=True)
    imported = all(any(c.startswith("velest-import reference") for c in comments_of(t)) for _, _, t in drives)
    style = {"truth": dict(color="k", lw=1.6, label="imported reference" if imported else "ground truth"),
             "target": dict(color="tab:green", lw=1.0, ls="--", label="reference target"),
             "reference": dict(color="tab:blue", lw=1.0, label="reference MKF"),
             "baseline": dict(color="tab:red", lw=1.0, label="velest MKF (single-track)"),
             "paper": dict(color="darkgoldenrod", lw=1.0, label="paper MKF")}
    # the extra estimators get colours the fixed series do not use
    free = ["tab:orange", "tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan", "tab:gray"]
    for i, (e, _) in enumerate(extra):
        style[e] = dict(lw=1.0, label=e, color=free[i % len(free)])
    written = []

    def series(ax, d, col, t0, t1, which=("truth", "target", "reference", "baseline")):
        for k in list(which) + [e for e, _ in extra]:
            if k in d and col in d[k]:  # an imported reference may lack the state
                s = d[k]
                m = (s["t_s"] >= t0) & (s["t_s"] <= t1)
                ax.plot(s["t_s"][m], s[col][m], **style[k])

    def save(fig, name):
        p = os.path.join(pdir, name)
        fig.tight_layout()
        fig.savefig(p, dpi=110)
        plt.close(fig)
        written.append(p)

    def pick(score):
        best = max(data, key=lambda nd: score(nd[1]))
        return best if score(best[1]) > -np.inf else None

    # One function per figure; a figure whose columns the drives lack is skipped with a message.
    def fig_vy_lap():
        # vy over a lap: the drive with the largest lateral velocity, the 60 s after it first moves.
        nd = pick(lambda d: np.nanmax(np.abs(d["truth"]["vy_m_s"])))
        if nd:
            n, d = nd
            t = d["truth"]
            moving = t["t_s"][t["vx_m_s"] > 1.0]
            t0 = moving[0] if len(moving) else 0.0
            fig, ax = plt.subplots(figsize=(10, 4))
            series(ax, d, "vy_m_s", t0, t0 + 60.0)
            ax.set(xlabel="t [s]", ylabel="vy [m/s]", title="Lateral velocity over a lap (%s)" % n)
            ax.legend(loc="upper right", fontsize=8)
            save(fig, "vy_lap.png")
            # error along the track map
            if "x_m" in t and "baseline" in d:
                fig, axs = plt.subplots(1, 2, figsize=(12, 5))
                for ax, mode in zip(axs, ["baseline", "reference"]):
                    if mode not in d:
                        continue
                    xa, xb = aligned(t, d[mode])
                    err = np.abs(d[mode]["vy_m_s"][xb] - t["vy_m_s"][xa])
                    sc = ax.scatter(t["x_m"][xa], t["y_m"][xa], c=err, s=2, cmap="inferno", vmin=0,
                                    vmax=max(0.05, float(np.nanpercentile(err, 99))))
                    ax.set(aspect="equal", xlabel="x [m]", ylabel="y [m]", title="|vy error| %s MKF (%s)" % (mode, n))
                    fig.colorbar(sc, ax=ax, label="m/s")
                save(fig, "vy_error_map.png")

    def fig_launch():
        # launch
        nd = pick(lambda d: float(np.sum(has_event(d["truth"], "launch"))) if np.any(has_event(d["truth"], "launch"))
                  else -np.inf)
        if nd is None:
            nd = pick(lambda d: float(np.nanmax(d["truth"]["ax_m_s2"])))
        if nd:
            n, d = nd
            t = d["truth"]
            lm = has_event(t, "launch")
            t0 = t["t_s"][lm][0] if np.any(lm) else t["t_s"][np.argmax(t["vx_m_s"] > 0.2)]
            fig, ax = plt.subplots(figsize=(8, 4))
            series(ax, d, "vx_m_s", t0 - 0.5, t0 + 3.5)
            ax.set(xlabel="t [s]", ylabel="vx [m/s]", title="Launch (%s)" % n)
            ax.legend(fontsize=8)
            save(fig, "launch_vx.png")

    def fig_high_sideslip():
        # high sideslip
        col = "beta_rear_rad"
        nd = pick(lambda d: float(np.nanmax(np.abs(d["truth"][col]))) if col in d["truth"] else -np.inf)
        if nd:
            n, d = nd
            t = d["truth"]
            k = int(np.nanargmax(np.abs(t[col])))
            tc = t["t_s"][k]
            fig, axs = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
            series(axs[0], d, "vy_m_s", tc - 3, tc + 3)
            axs[0].set(ylabel="vy [m/s]", title="High sideslip: %.1f deg at the rear axle (%s)" % (
                math.degrees(abs(t[col][k])), n))
            axs[0].legend(fontsize=8)
            m = (t["t_s"] >= tc - 3) & (t["t_s"] <= tc + 3)
            axs[1].plot(t["t_s"][m], np.degrees(t[col][m]), "k")
            axs[1].set(xlabel="t [s]", ylabel="rear sideslip [deg]")
            save(fig, "high_sideslip_vy.png")

    def fig_imu_freeze():
        # IMU freeze
        nd = pick(lambda d: 1.0 if np.any(has_event(d["truth"], "freeze")) else -np.inf)
        if nd:
            n, d = nd
            t = d["truth"]
            fm = has_event(t, "freeze")
            tf0, tf1 = t["t_s"][fm][0], t["t_s"][fm][-1]
            fig, ax = plt.subplots(figsize=(10, 4))
            if "baseline" in d:
                b = d["baseline"]
                m = (b["t_s"] >= tf0 - 3) & (b["t_s"] <= tf0 + 6)
                ax.plot(b["t_s"][m], b["imu1_ay_raw"][m], color="0.6", lw=0.6, label="IMU1 ay (raw)")
                ax.plot(b["t_s"][m], b["imu2_ay_raw"][m], color="gold", lw=1.2, label="IMU2 ay (raw, frozen)")
            series(ax, d, "ay_m_s2", tf0 - 3, tf0 + 6)
            ax.axvspan(tf0, min(tf1, tf0 + 6), color="gold", alpha=0.15)
            ax.set(xlabel="t [s]", ylabel="ay [m/s^2]", title="IMU2 freeze at t = %.1f s (%s)" % (tf0, n))
            ax.legend(fontsize=8, loc="upper right")
            save(fig, "imu_freeze_ay.png")

    def fig_bias_calibration():
        # standstill bias calibration
        n, d = data[0]
        if "baseline" in d:
            b = d["baseline"]
            t = d["truth"]
            moving = t["t_s"][t["vx_m_s"] > 0.5]
            t1 = (moving[0] if len(moving) else 3.0) - 0.05  # the standstill only: the biases stay visible
            m = b["t_s"] <= t1
            fig, axs = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
            for ax, c, raw in ((axs[0], "ax_m_s2", "ax_raw"), (axs[1], "yaw_rate_rad_s", "r_raw")):
                ax.plot(b["t_s"][m], b["imu1_" + raw][m], color="0.55", lw=0.7, label="IMU1 raw")
                ax.plot(b["t_s"][m], b["imu2_" + raw][m], color="tab:orange", lw=0.7, label="IMU2 raw")
                series(ax, d, c, 0, t1, which=("truth", "baseline"))
                cal = b["t_s"][b["calibration"] >= 1]
                if len(cal):
                    ax.axvline(cal[0], color="tab:purple", ls=":", label="calibration done")
                ax.set(ylabel=c)
                ax.legend(fontsize=7, loc="upper left")
            axs[0].set(title="Standstill bias calibration (%s)" % n)
            axs[1].set(xlabel="t [s]")
            save(fig, "bias_calibration.png")
    def fig_reliability():
        # expected against observed coverage of the central interval +- k std, k from the Gaussian quantiles
        from statistics import NormalDist
        levels = np.linspace(0.05, 0.99, 48)
        ks = np.array([NormalDist().inv_cdf(0.5 + p / 2) for p in levels])
        dd = [d for _, d in data]
        ests = [e for e in ["baseline", "reference"] + [e for e, _ in extra]]
        fig, axs = plt.subplots(1, 2, figsize=(10, 4.6))
        drawn = False
        for ax, (label, col) in zip(axs, COVERAGE_STATES[:2]):
            ax.plot([0, 1], [0, 1], color="0.6", ls=":", lw=1, label="calibrated")
            for e in ests:
                z, _ = normalised_errors(dd, e, col, args.warmup_s)
                if z is None or not len(z):
                    continue
                obs = [np.mean(z <= k) for k in ks]
                st = dict(style.get(e, {}))
                st.pop("ls", None)
                ax.plot(levels, obs, **st)
                drawn = True
            ax.set(xlabel="expected coverage (central interval)", ylabel="observed share of errors inside",
                   title="Reliability: %s" % label, xlim=(0, 1), ylim=(0, 1))
            ax.legend(fontsize=7, loc="upper left")
        if drawn:
            save(fig, "reliability.png")
        else:
            plt.close(fig)
    for fig in (fig_vy_lap, fig_launch, fig_high_sideslip, fig_imu_freeze, fig_bias_calibration, fig_reliability):
        try:
            fig()
        except KeyError as e:
            print("velest_eval: plots: %s skipped: the drives lack column %s" % (fig.__name__[4:], e))
    for p in written:
        print("velest_eval: wrote " + p)


# ----------------------------------------------------------------------------------------------- benchmark
def drive_errors(truth, est, col, warmup_s):
    """est - truth of one state on the common grid (first warmup_s excluded, NaN dropped); None if absent."""
    if col not in truth or col not in est:
        return None
    xa, xb = aligned(truth, est)
    keep = truth["t_s"][xa] >= warmup_s
    e = est[col][xb][keep] - truth[col][xa][keep]
    return e[np.isfinite(e)]


def rms(e):
    return float(np.sqrt(np.mean(e ** 2))) if e is not None and len(e) else float("nan")


def meta_value(meta, field):
    """A drive's meta value by name: the [variation] table's first, then the top level; None if absent."""
    v = meta.get("variation", {}).get(field, meta.get(field))
    return float(v) if isinstance(v, (int, float)) else None


def benchmark_scores(args, extra):
    """{drive: {"group", "meta", est: {col: errors}, "zero": {vy: errors}}} for the benchmark's drives."""
    manifest = os.path.join(args.dataset or "", "manifest.csv")
    if not args.dataset or not os.path.exists(manifest):
        sys.exit("velest_eval: benchmark: needs --dataset DIR with the manifest.csv of velest-sim benchmark")
    m, _ = read_table(manifest)
    if "group" not in m:
        sys.exit("velest_eval: benchmark: %s has no group column (not written by velest-sim benchmark)" % manifest)
    estimators = [(e, sfx) for e, sfx in extra] + [(mode, mode) for mode in MODES if (mode, mode) not in extra]
    out = {}
    for name, group in zip(m["drive"], m["group"]):
        base = os.path.join(args.dataset, name)
        truth, _ = read_table(base + ".truth.csv")
        d = {"group": group, "meta": drive_meta(base + ".log")}
        for est, sfx in estimators:
            path = os.path.join(args.out, "%s.%s.csv" % (name, sfx))
            if os.path.exists(path):
                tab, _ = read_table(path)
                d[est] = {col: drive_errors(truth, tab, col, args.warmup_s) for _, col, _ in STATES}
        keep = truth["t_s"] >= args.warmup_s
        d["zero"] = {"vy_m_s": -truth["vy_m_s"][keep]}
        out[name] = d
    shown = [e for e, _ in estimators if any(e in d for d in out.values())]
    if not shown:
        sys.exit("velest_eval: benchmark: no estimator CSVs in %s (give --estimator NAME=SUFFIX, or run `run`)"
                 % args.out)
    return out, shown


def pooled(drives, est, col):
    es = [d[est][col] for d in drives.values() if est in d and d[est].get(col) is not None and len(d[est][col])]
    return rms(np.concatenate(es)) if es else float("nan")


def benchmark_rows(label, drives, shown):
    """One table row per estimator for a set of drives: states' RMSE, vy = 0, ratio, worst drive."""
    rows = []
    zero = pooled(drives, "zero", "vy_m_s")
    for est in shown:
        vals = [pooled(drives, est, col) for _, col, _ in STATES]
        worst, worst_q = "", float("nan")
        for name, d in drives.items():
            if est in d:
                q = rms(d[est]["vy_m_s"]) / max(rms(d["zero"]["vy_m_s"]), 1e-9)
                if not np.isfinite(worst_q) or q > worst_q:
                    worst, worst_q = name, q
        rows.append([label, est, len(drives)] + vals + [zero, zero / vals[1] if vals[1] > 0 else float("nan"),
                                                        worst, worst_q])
    return rows


def cmd_benchmark(args, extra):
    scores, shown = benchmark_scores(args, extra)
    groups = []
    for d in scores.values():
        if d["group"] not in groups:
            groups.append(d["group"])
    rows = []
    for g in groups + ["all"]:
        sel = {n: d for n, d in scores.items() if g in ("all", d["group"])}
        rows += benchmark_rows(g, sel, shown)
    by_rows = []
    if args.by:
        vals = {n: meta_value(d["meta"], args.by) for n, d in scores.items()}
        have = sorted((v, n) for n, v in vals.items() if v is not None)
        if not have:
            sys.exit("velest_eval: benchmark: no drive's meta has %s" % args.by)
        thirds = np.array_split(np.array([n for _, n in have], dtype=object), 3)
        for part in thirds:
            if not len(part):
                continue
            lo, hi = vals[part[0]], vals[part[-1]]
            by_rows += benchmark_rows("%s %.4g-%.4g" % (args.by, lo, hi), {n: scores[n] for n in part}, shown)
    head = ["group", "estimator", "drives"] + ["%s RMSE (%s)" % (l, u) for l, _, u in STATES] + \
        ["vy = 0 RMSE", "vy = 0 / vy", "worst drive (vy / vy = 0)", "its vy / vy = 0"]
    lines = ["# velest benchmark", "",
             "Drives of `%s` (manifest.csv), RMSE against ground truth, first %.1f s of each drive excluded, pooled "
             "over each group's drives. vy = 0 / vy: how many times better than no estimate at all; worst drive: "
             "the drive whose vy RMSE is the largest share of its own vy = 0 RMSE (above 1: worse than vy = 0)."
             % (args.dataset, args.warmup_s), "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    fmt = lambda r: "| " + " | ".join(  # noqa: E731
        [str(r[0]), str(r[1]), str(r[2])] + ["%.3f" % v if np.isfinite(v) else "" for v in r[3:9]] +
        ["%.1fx" % r[9] if np.isfinite(r[9]) else "", str(r[10]), "%.2f" % r[11] if np.isfinite(r[11]) else ""]) + " |"
    lines += [fmt(r) for r in rows]
    if by_rows:
        lines += ["", "## By %s (the drives in three parts by the meta value)" % args.by, "",
                  "| " + " | ".join(head) + " |", "|" + "---|" * len(head)] + [fmt(r) for r in by_rows]
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "benchmark.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    with open(os.path.join(args.out, "benchmark.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["group", "estimator", "drives"] + [c for _, c, _ in STATES] +
                   ["zero_vy", "zero_over_vy", "worst_drive", "worst_vy_over_zero"])
        for r in rows + by_rows:
            w.writerow(r[:3] + ["%.5f" % v for v in r[3:10]] + [r[10], "%.4f" % r[11]])
    print("\n".join(lines))
    print("velest_eval: wrote %s/benchmark.md and benchmark.csv" % args.out)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("command", choices=["run", "targets", "baselines", "table", "plots", "all", "benchmark"])
    ap.add_argument("logs", nargs="*", help="drive logs <name>.log (next to <name>.truth.csv)")
    ap.add_argument("--dataset", help="dataset folder (manifest.csv from velest-sim, or <split>/ subfolders)")
    ap.add_argument("--split", default="test", help="train/test/validation/all (default test)")
    ap.add_argument("--manifest", help="the dataset's manifest of drives and splits (default manifest.csv; "
                                       "tools/import/splits.py writes manifest.<config>.csv per split config)")
    ap.add_argument("--out", default="build/eval", help="output folder (default build/eval)")
    ap.add_argument("--runner", default="build/release/tools/eval/velest-eval-run")
    ap.add_argument("--config", help="car configuration (default: the runner's, app/config/fs-car.toml)")
    ap.add_argument("--features-tool", default="build/release/tools/features/velest-features",
                    help="velest-features (for the baselines' signals)")
    ap.add_argument("--sigma-s", type=float, default=0.025, help="Gaussian sigma of the target smoothing (s)")
    ap.add_argument("--warmup-s", type=float, default=1.0)
    ap.add_argument("--estimator", action="append", default=[], metavar="NAME=SUFFIX",
                    help="another estimator's per-drive CSV <out>/<name>.<SUFFIX>.csv (same columns), e.g. rnn1=rnn1")
    ap.add_argument("--by", help="benchmark: also split the drives in three by this meta value "
                                 "(a [variation] field such as mass_scale, or ambient_C, aggression)")
    args = ap.parse_args()
    extra = [tuple(e.split("=", 1)) if "=" in e else (e, e) for e in args.estimator]
    if args.command == "benchmark":
        cmd_benchmark(args, extra)
        return
    drives = drives_of(args)
    if args.command in ("run", "all"):
        cmd_run(args, drives)
    if args.command in ("targets", "all"):
        cmd_targets(args, drives)
    if args.command == "baselines" or (args.command == "all" and os.path.exists(args.features_tool)):
        cmd_baselines(args, drives)
    if args.command in ("table", "all"):
        cmd_table(args, drives, extra)
    if args.command in ("plots", "all"):
        cmd_plots(args, drives, extra)


if __name__ == "__main__":
    main()
