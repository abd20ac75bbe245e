#!/usr/bin/env python3
"""Compares the estimate frames of two candump logs (velest run on vcan vs
velest replay): decodes VELEST_EST_VEL with the scalings read from
drivers/velest.dbc, aligns the two series at the car's first move, and checks
that they agree within what timing can explain."""
import pathlib
import re
import sys

import numpy as np

DBC = pathlib.Path(__file__).resolve().parents[2] / "drivers" / "velest.dbc"


def signal_layout(message):
    text = DBC.read_text()
    m = re.search(r"^BO_ (\d+) %s: .*?(?=^BO_ |\Z)" % message, text, re.M | re.S)
    sigs = {}
    for s in re.finditer(r"SG_ (\w+) : (\d+)\|(\d+)@1([+-]) \(([^,]+),([^)]+)\)", m.group(0)):
        name, start, size, sign, scale, offset = s.groups()
        sigs[name] = (int(start), int(size), sign == "-", float(scale), float(offset))
    return int(m.group(1)), sigs


def read(path, can_id, sigs):
    t, rows = [], []
    for line in open(path):
        m = re.match(r"\((\d+\.\d+)\) \S+ ([0-9A-Fa-f]+)#([0-9A-Fa-f]*)", line)
        if not m or int(m.group(2), 16) != can_id:
            continue
        raw = int.from_bytes(bytes.fromhex(m.group(3)), "little")
        vals = []
        for name in ("vx_mps", "vy_mps"):
            start, size, signed, scale, offset = sigs[name]
            v = (raw >> start) & ((1 << size) - 1)
            if signed and v >= 1 << (size - 1):
                v -= 1 << size
            vals.append(v * scale + offset)
        t.append(float(m.group(1)))
        rows.append(vals)
    return np.array(t), np.array(rows)


def main():
    can_id, sigs = signal_layout("VELEST_EST_VEL")
    t_run, run = read(sys.argv[1], can_id, sigs)
    t_rep, rep = read(sys.argv[2], can_id, sigs)
    # velest sends one estimate frame per cycle: its own 5 ms grid is the time
    # base (capture stamps in a loaded VM do not keep time well).
    t_run = np.arange(len(t_run)) * 0.005
    t_rep = np.arange(len(t_rep)) * 0.005
    print("compare: %d estimate frames captured from velest run, %d from velest replay" % (len(t_run), len(t_rep)))
    if len(t_run) < 0.8 * len(t_rep):
        sys.exit("compare: FAIL: velest run sent too few estimate frames")
    # Align: the lag (within 5 s) that best matches vx; canplayer starts the
    # drive at an arbitrary wall-clock time.
    step = 0.005
    g_run = np.arange(t_run[0], t_run[-1], step)
    g_rep = np.arange(t_rep[0], t_rep[-1], step)
    vx_run = np.interp(g_run, t_run, run[:, 0])
    vx_rep = np.interp(g_rep, t_rep, rep[:, 0])
    n = min(len(vx_run), len(vx_rep)) - int(5 / step)
    best = min(range(-int(5 / step), int(5 / step) + 1),
               key=lambda k: np.mean((vx_run[max(k, 0):max(k, 0) + n] - vx_rep[max(-k, 0):max(-k, 0) + n]) ** 2))
    shift = (g_run[0] - g_rep[0]) + best * step
    print("compare: velest run's stream is %.3f s after replay's (best vx match)" % shift)
    t_run = t_run - shift
    lo, hi = max(t_run[0], t_rep[0]) + 0.5, min(t_run[-1], t_rep[-1]) - 0.5
    grid = np.arange(lo, hi, step)
    ok = True
    for i, (name, tol) in enumerate((("vx", 0.25), ("vy", 0.15))):
        a = np.interp(grid, t_run, run[:, i])
        b = np.interp(grid, t_rep, rep[:, i])
        rms = float(np.sqrt(np.mean((a - b) ** 2)))
        print("compare: %s: RMS difference %.4f m/s over %.1f s (limit %.2f)" % (name, rms, hi - lo, tol))
        ok &= rms < tol
    if not ok:
        sys.exit("compare: FAIL")
    print("compare: ok")


if __name__ == "__main__":
    main()
