#!/usr/bin/python3
"""Draw one velest-sim drive: the track coloured by rear-axle sideslip, and the true
velocities and yaw rate against what the sensors imply.

    /usr/bin/python3 tools/sim/plot_drive.py <dir>/<name> [--out file.png]

Reads <name>.truth.csv and <name>.log (candump -L). The CAN frames are decoded with the
signal definitions parsed from drivers/velest.dbc (tools/dbcgen's parser), and the geometry
(gear ratio, wheel radius, sensor positions) is read from app/config/fs-car.toml, so no ID or
scaling is repeated here.
"""
import argparse
import csv
import os
import sys
import tomllib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "tools", "dbcgen"))
import dbcgen  # noqa: E402


def read_truth(path):
    meta = {}
    with open(path) as f:
        lines = [ln for ln in f]
    body = []
    for ln in lines:
        if ln.startswith("#"):
            k, _, v = ln[1:].partition(":")
            meta[k.strip()] = v.strip()
        else:
            body.append(ln)
    rows = list(csv.DictReader(body))
    cols = {}
    for k in rows[0].keys():
        try:
            cols[k] = np.array([float(r[k]) for r in rows])
        except ValueError:
            cols[k] = [r[k] for r in rows]
    return meta, cols


def decode(value_bytes, sig):
    raw = int.from_bytes(value_bytes, "little")
    v = (raw >> sig.start) & ((1 << sig.length) - 1)
    if sig.signed and v & (1 << (sig.length - 1)):
        v -= 1 << sig.length
    return v * sig.factor + sig.offset


def read_log(path, dbc, t0):
    by_id = {m.id: m for m in dbc.messages}
    out = {}
    with open(path) as f:
        for ln in f:
            parts = ln.split()
            if len(parts) != 3:
                continue
            t = float(parts[0].strip("()")) - t0
            cid, _, data = parts[2].partition("#")
            m = by_id.get(int(cid, 16))
            if m is None:
                continue
            b = bytes.fromhex(data)
            rec = out.setdefault(m.name, {"t": []})
            rec["t"].append(t)
            for s in m.signals:
                if s.order == "intel" and s.name not in ("counter", "crc"):
                    rec.setdefault(s.name, []).append(decode(b, s))
    return {k: {kk: np.array(vv) for kk, vv in v.items()} for k, v in out.items()}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("drive", help="path prefix of the drive (<dir>/<name>)")
    ap.add_argument("--out", help="output image (default <drive>.png)")
    a = ap.parse_args()
    meta, tr = read_truth(a.drive + ".truth.csv")
    t0 = float(meta["t0_unix_s"])
    with open(os.path.join(ROOT, "drivers", "velest.dbc")) as f:
        dbc = dbcgen.parse_dbc(f.read())
    with open(os.path.join(ROOT, "app", "config", "fs-car.toml"), "rb") as f:
        veh = tomllib.load(f)["vehicle"]
    log = read_log(a.drive + ".log", dbc, t0) if os.path.exists(a.drive + ".log") else {}

    fig = plt.figure(figsize=(14, 10))
    ax_map = fig.add_subplot(2, 2, 1)
    beta_deg = np.degrees(tr["beta_rear_rad"])
    lim = max(5.0, float(np.percentile(np.abs(beta_deg), 99.5)))
    sc = ax_map.scatter(tr["x_m"], tr["y_m"], c=beta_deg, s=2, cmap="coolwarm", vmin=-lim, vmax=lim)
    fig.colorbar(sc, ax=ax_map, label="rear-axle sideslip [deg]")
    ax_map.set_aspect("equal")
    ax_map.set_title(f"{meta.get('drive', '')}: {meta.get('track', '')}, {meta.get('surface', '')}")
    ax_map.set_xlabel("x [m]")
    ax_map.set_ylabel("y [m]")

    t = tr["t_s"]
    gear = float(veh["gear_ratio"])
    radius = np.array(veh["wheel_radius_m"], dtype=float)
    ax_vx = fig.add_subplot(2, 2, 2)
    ax_vx.plot(t, tr["vx_m_s"], "k", lw=1.2, label="true vx")
    names = ["INVERTER_FL", "INVERTER_FR", "INVERTER_RL", "INVERTER_RR"]
    if all(n in log for n in names):
        tt = log[names[0]]["t"]
        ws = [np.interp(tt, log[n]["t"], log[n]["motor_speed_rpm"]) * 2 * np.pi / 60 / gear * radius[i]
              for i, n in enumerate(names)]
        ax_vx.plot(tt, np.mean(ws, axis=0), lw=0.7, label="mean wheel speed x R")
    if "OPTICAL_VELOCITY" in log:
        o = log["OPTICAL_VELOCITY"]
        ax_vx.plot(o["t"], o["vx_mps"], lw=0.7, label="optical vx")
    if "GNSS_VELOCITY" in log:
        g = log["GNSS_VELOCITY"]
        ax_vx.plot(g["t"], g["vx_mps"], ".", ms=2, label="GNSS vx")
    ax_vx.set_ylabel("vx [m/s]")
    ax_vx.legend(loc="upper right", fontsize=8)

    ax_vy = fig.add_subplot(2, 2, 4, sharex=ax_vx)
    ax_vy.plot(t, tr["vy_m_s"], "k", lw=1.2, label="true vy")
    if "OPTICAL_VELOCITY" in log:
        o = log["OPTICAL_VELOCITY"]
        px = float(veh["optical_m"][0])
        r = np.interp(o["t"], t, tr["yaw_rate_rad_s"])
        ax_vy.plot(o["t"], o["vy_mps"] - r * px, lw=0.7, label="optical vy at CoG")
    if "GNSS_VELOCITY" in log:
        g = log["GNSS_VELOCITY"]
        px = float(veh["gnss_m"][0])
        r = np.interp(g["t"], t, tr["yaw_rate_rad_s"])
        ax_vy.plot(g["t"], g["vy_mps"] - r * px, ".", ms=2, label="GNSS vy at CoG")
    ax_vy.set_ylabel("vy [m/s]")
    ax_vy.set_xlabel("t [s]")
    ax_vy.legend(loc="upper right", fontsize=8)

    ax_r = fig.add_subplot(2, 2, 3)
    ax_r.plot(t, tr["yaw_rate_rad_s"], "k", lw=1.2, label="true yaw rate")
    for n in ("IMU1", "IMU2"):
        if n in log:
            ax_r.plot(log[n]["t"], log[n]["yaw_rate_radps"], lw=0.6, label=f"{n} gyro")
    ax_r.set_ylabel("yaw rate [rad/s]")
    ax_r.set_xlabel("t [s]")
    ax_r.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    out = a.out or a.drive + ".png"
    fig.savefig(out, dpi=110)
    print(out)


if __name__ == "__main__":
    main()
