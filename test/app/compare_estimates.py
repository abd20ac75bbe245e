#!/usr/bin/env python3
"""The vcan bench test's comparison (test/app/vcan_bench.sh).

  compare_estimates.py split <bus.log> <drive.log> <sensors.log>
      bus.log is everything candump captured on vcan0 while canplayer played
      the drive and `velest run` answered. Writes the sensor frames, with the
      kernel receive stamps velest saw, to sensors.log, and prints the grid
      instant (unix seconds) of velest run's 5 ms loop at or before the first
      sensor frame (velest run's grid is on multiples of 5 ms of the stamps'
      clock, as replay's): the --t0 of `velest replay` of sensors.log; then
      the --t0 that puts the drive's own log on the same grid.

  compare_estimates.py compare <bus.log> <drive.log> <replay-arrivals.log> <replay-log.log>
      Compares velest run's estimate frames (in bus.log) with
        - replay-arrivals.log: `velest replay sensors.log --t0 <grid>`, i.e. the
          same frames at the instants they really arrived, on the same grid.
          Timing is then the same, so the estimates agree except where the
          receive thread was late and a frame reached the ring after its
          cycle (velest run prints how many: "late into the ring");
        - replay-log.log: `velest replay` of the original log, whose frames
          carry the logger's time stamps instead. That difference is the
          effect of timing; velest run must not differ from it by more than
          replay of the real arrivals does, plus the same small allowance.

Estimate frames are decoded with the scalings read from drivers/velest.dbc.
"""
import pathlib
import re
import sys

import numpy as np

DBC = pathlib.Path(__file__).resolve().parents[2] / "drivers" / "velest.dbc"
PERIOD = 0.005
LINE = re.compile(r"\((\d+)\.(\d+)\) (\S+) ([0-9A-Fa-f]+)#([0-9A-Fa-f]*)")


def message(name):
    text = DBC.read_text()
    m = re.search(r"^BO_ (\d+) %s: .*?(?=^BO_ |\Z)" % name, text, re.M | re.S)
    sigs = {}
    for s in re.finditer(r"SG_ (\w+) : (\d+)\|(\d+)@1([+-]) \(([^,]+),([^)]+)\)", m.group(0)):
        sig, start, size, sign, scale, offset = s.groups()
        sigs[sig] = (int(start), int(size), sign == "-", float(scale), float(offset))
    return int(m.group(1)), sigs


def velest_ids():
    """Identifiers of every frame velest sends (DBC transmitter VELEST)."""
    return {int(m.group(1)) for m in re.finditer(r"^BO_ (\d+) \w+: \d+ VELEST\b", DBC.read_text(), re.M)}


def records(path):
    for line in open(path):
        m = LINE.match(line)
        if m:
            sec, frac, _, can_id, data = m.groups()
            yield int(sec) * 10**6 + int(frac.ljust(6, "0")[:6]), int(can_id, 16), data, line


def estimates(path, can_id, sigs):
    """Time stamps (us) and (vx, vy) of every estimate frame."""
    t, rows = [], []
    for us, cid, data, _ in records(path):
        if cid != can_id:
            continue
        raw = int.from_bytes(bytes.fromhex(data), "little")
        vals = []
        for name in ("vx_mps", "vy_mps"):
            start, size, signed, scale, offset = sigs[name]
            v = (raw >> start) & ((1 << size) - 1)
            if signed and v >= 1 << (size - 1):
                v -= 1 << size
            vals.append(v * scale + offset)
        t.append(us)
        rows.append(vals)
    return np.array(t, dtype=np.int64), np.array(rows)


def send_delay_us(bus):
    """velest run's grid instants are multiples of the period in receive-stamp
    time, and it sends each estimate right after its instant: the smallest
    send time modulo the period is its fastest wake-up plus compute."""
    est_id, sigs = message("VELEST_EST_VEL")
    t, _ = estimates(bus, est_id, sigs)
    if len(t) == 0:
        sys.exit("compare: FAIL: no estimate frame from velest run on the bus")
    return int((t % int(PERIOD * 1e6)).min())


def sensor_records(bus):
    own = velest_ids()
    return [r for r in records(bus) if r[1] not in own]


def log_offset_us(bus, drive):
    """Bus time minus the drive log's time of the same frames: where canplayer
    put the log (the median over all frames; canplayer keeps the log's gaps)."""
    b = [r[0] for r in sensor_records(bus)]
    d = [r[0] for r in records(drive)]
    if len(b) != len(d):
        print("compare: %d frames on the bus, %d in the log" % (len(b), len(d)), file=sys.stderr)
        return b[0] - d[0]
    return int(np.median(np.array(b, dtype=np.int64) - np.array(d, dtype=np.int64)))


def grid_t0(first_us):
    """The first grid instant at or after `first_us` (as velest replay picks it)."""
    period_us = int(PERIOD * 1e6)
    return -(-first_us // period_us) * period_us


def seconds(us):
    return "%d.%06d" % (us // 10**6, us % 10**6)


def split(bus, drive, out):
    sensors = sensor_records(bus)
    if not sensors:
        sys.exit("compare: FAIL: no sensor frame on the bus")
    with open(out, "w") as f:
        f.writelines(r[3] for r in sensors)
    t0 = grid_t0(sensors[0][0])
    offset = log_offset_us(bus, drive)
    print(seconds(t0), seconds(t0 - offset))
    print("compare: %d sensor frames on the bus; velest run sent its estimates at least %.3f ms after their grid"
          " instant; the log starts %.3f s into the capture" % (len(sensors), send_delay_us(bus) / 1000,
                                                                  (sensors[0][0] - next(records(bus))[0]) / 1e6),
          file=sys.stderr)


def by_grid(t_us, rows):
    """Estimates keyed by the grid instant each belongs to (the last one at or before its time stamp)."""
    period_us = int(PERIOD * 1e6)
    return {int(t // period_us): r for t, r in zip(t_us, rows)}


def compare(bus, drive, replay_arrivals, replay_log):
    est_id, sigs = message("VELEST_EST_VEL")
    offset = log_offset_us(bus, drive)
    t_run, run = estimates(bus, est_id, sigs)
    t_arr, arr = estimates(replay_arrivals, est_id, sigs)
    t_log, log = estimates(replay_log, est_id, sigs)
    # replay writes each frame at its grid instant: on the bus grid directly
    # (arrivals), or in log time, which the offset puts on the bus grid.
    run_k = by_grid(t_run, run)
    arr_k = by_grid(t_arr, arr)
    log_k = by_grid(t_log + offset + int(PERIOD * 5e5), log)  # + half a period: rounding of the offset
    common = sorted(set(run_k) & set(arr_k) & set(log_k))
    print("compare: velest run sent %d estimates; replay of the arrivals %d, of the log %d; %d grid instants in common"
          % (len(run_k), len(arr_k), len(log_k), len(common)))
    if len(common) < 0.9 * len(arr_k):
        sys.exit("compare: FAIL: velest run skipped more than 10% of the cycles")
    a = np.array([run_k[k] for k in common])
    b = np.array([arr_k[k] for k in common])
    c = np.array([log_k[k] for k in common])
    ok = True
    limit_same = 0.05  # measured 0.018 (vx), 0.0012 (vy) with 217 frames late into the ring (UML, loaded host)
    for i, name in enumerate(("vx", "vy")):
        lsb = sigs[name + "_mps"][3]
        same = float(np.sqrt(np.mean((a[:, i] - b[:, i]) ** 2)))
        worst = float(np.max(np.abs(a[:, i] - b[:, i])))
        identical = float(np.mean(np.abs(a[:, i] - b[:, i]) < lsb / 2))
        timing = float(np.sqrt(np.mean((b[:, i] - c[:, i]) ** 2)))
        run_vs_log = float(np.sqrt(np.mean((a[:, i] - c[:, i]) ** 2)))
        print("compare: %s: run vs replay of the arrivals: RMS %.4f m/s, worst %.4f (%d LSB), %.1f%% identical;"
              " limit RMS %.2f" % (name, same, worst, round(worst / lsb), 100 * identical, limit_same))
        print("compare: %s: run vs replay of the log: RMS %.4f m/s; effect of timing (arrivals vs log stamps)"
              " %.4f; limit %.4f" % (name, run_vs_log, timing, timing + limit_same))
        ok &= same < limit_same and run_vs_log < timing + limit_same
    if not ok:
        sys.exit("compare: FAIL")
    print("compare: ok")


if __name__ == "__main__":
    if len(sys.argv) == 5 and sys.argv[1] == "split":
        split(sys.argv[2], sys.argv[3], sys.argv[4])
    elif len(sys.argv) == 6 and sys.argv[1] == "compare":
        compare(*sys.argv[2:6])
    else:
        sys.exit(__doc__)
