#!/usr/bin/env python3
"""The vcan bench test's comparison (test/app/vcan_bench.sh).

  compare_estimates.py split <bus.log> <drive.log> <sensors.log>
      bus.log is everything candump captured on vcan0 while canplayer played
      the drive and `velest run` answered. Writes the sensor frames, with the
      kernel receive stamps velest saw, to sensors.log, and prints the grid
      instant (unix seconds) of velest run's first cycle (its grid is on
      multiples of 5 ms of the stamps' clock, as replay's; the run steps
      through the cycles before the first sensor frame, so the replay does
      too): the --t0 of `velest replay` of sensors.log; then
      the --t0 that puts the drive's own log on the same grid. Also writes
      sensors.cycles.txt, the instants velest run had a cycle at (a period it
      skipped under load has no estimate frame), for `velest replay --cycles-at`.

  compare_estimates.py compare <bus.log> <drive.log> <replay-arrivals.log> <replay-log.log> [outage]
      Compares velest run's estimate frames (in bus.log) with
        - replay-arrivals.log: `velest replay sensors.log --t0 <grid> --cycles-at
          sensors.cycles.txt`, i.e. the same frames at the instants they really
          arrived, on the same grid, with the same periods skipped.
          Timing is then the same, so the estimates agree except where the
          receive thread was late and a frame reached the ring after its
          cycle (velest run prints how many: "late into the ring");
        - replay-log.log: `velest replay` of the original log, whose frames
          carry the logger's time stamps instead. That difference is the
          effect of timing; velest run must not differ from it by more than
          replay of the real arrivals does, plus the same small allowance.

      Always: at every instant a diagnostics frame reports (named by its
      alive counter, not by when it was sent), IMU1, the
      inverters and the steering must be flagged invalid when the capture
      shows them silent for longer than the MKF's staleness limit (never
      valid while silent; invalid while fresh at most 1%, for frames that
      reached velest's ring late).
      With "outage" (the interface went down and up during the drive), the
      estimates are only printed, and the capture must show the outage.

Estimate frames are decoded with the scalings read from drivers/velest.dbc.
"""
import os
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
    """Grid instants (us) and (vx, vy) of every estimate frame. velest takes the
    frame's alive counter from its cycle's grid index, so the instant is the
    last one at or before the frame's time stamp with that index modulo the
    counter's range (a late cycle's frame may go out after the next instant)."""
    t, rows = [], []
    c_start, c_size = sigs["counter"][0], sigs["counter"][1]
    period_us = int(PERIOD * 1e6)
    for us, cid, data, _ in records(path):
        if cid != can_id:
            continue
        raw = int.from_bytes(bytes.fromhex(data), "little")
        k = us // period_us
        k -= (k - ((raw >> c_start) & ((1 << c_size) - 1))) % (1 << c_size)
        vals = []
        for name in ("vx_mps", "vy_mps"):
            start, size, signed, scale, offset = sigs[name]
            v = (raw >> start) & ((1 << size) - 1)
            if signed and v >= 1 << (size - 1):
                v -= 1 << size
            vals.append(v * scale + offset)
        t.append(k * period_us)
        rows.append(vals)
    return np.array(t, dtype=np.int64), np.array(rows)


def send_delays_us(bus):
    """How long after its grid instant velest run sent each estimate (its
    instants are multiples of the period in receive-stamp time)."""
    est_id, sigs = message("VELEST_EST_VEL")
    t, _ = estimates(bus, est_id, sigs)
    sent = np.array([us for us, cid, _, _ in records(bus) if cid == est_id], dtype=np.int64)
    if len(t) == 0:
        sys.exit("compare: FAIL: no estimate frame from velest run on the bus")
    return sent - t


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
    # the grid instants velest run had a cycle at (its estimate frames; a skipped period has none)
    est_id, sigs = message("VELEST_EST_VEL")
    t_run, _ = estimates(bus, est_id, sigs)
    with open(os.path.splitext(out)[0] + ".cycles.txt", "w") as f:
        f.writelines(seconds(int(t)) + "\n" for t in sorted(set(t_run)))
    # the replays start at velest run's first cycle: the run's MKF stepped through the cycles before the
    # first sensor frame too (an MKF whose start-up counts cycles, not samples, differs without them)
    t0 = min(grid_t0(sensors[0][0]), int(min(t_run))) if len(t_run) else grid_t0(sensors[0][0])
    offset = log_offset_us(bus, drive)
    print(seconds(t0), seconds(t0 - offset))
    delay = send_delays_us(bus)
    print("compare: %d sensor frames on the bus; velest run sent its estimates %.3f ms (median), %.3f ms (worst)"
          " after their grid instant; the log starts %.3f s into the capture"
          % (len(sensors), np.median(delay) / 1000, delay.max() / 1000, (sensors[0][0] - next(records(bus))[0]) / 1e6),
          file=sys.stderr)


def by_grid(t_us, rows):
    """Estimates keyed by the grid instant each belongs to (the last one at or before its time stamp)."""
    period_us = int(PERIOD * 1e6)
    return {int(t // period_us): r for t, r in zip(t_us, rows)}


def diagnostics_every():
    """Grid instants per diagnostics instant ([estimator] diagnostics_every of the car file the bench runs)."""
    text = (DBC.parents[1] / "app" / "config" / "fs-car.toml").read_text()
    return int(re.search(r"^diagnostics_every = (\d+)", text, re.M).group(1))


def flags(path, name, signals):
    """The grid instant (us) each diagnostics frame `name` reports, and its
    named 1-bit signals. velest sends diagnostics at the grid instants whose
    index is a multiple of diagnostics_every, with the alive counter = index /
    diagnostics_every: the instant is the last such one at or before the
    frame's time stamp with that counter (a late cycle sends after later
    instants; its send time would judge it against the wrong instant)."""
    can_id, sigs = message(name)
    c_start, c_size = sigs["counter"][0], sigs["counter"][1]
    every_us = int(PERIOD * 1e6) * diagnostics_every()
    out = []
    for us, cid, data, _ in records(path):
        if cid == can_id:
            raw = int.from_bytes(bytes.fromhex(data), "little")
            k = us // every_us
            k -= (k - ((raw >> c_start) & ((1 << c_size) - 1))) % (1 << c_size)
            out.append((k * every_us, [(raw >> sigs[s][0]) & 1 for s in signals]))
    return out


def staleness_ms():
    """The MKF's staleness limits (estimation/.../mkf_config.hpp, the one source), in ms."""
    text = (DBC.parents[1] / "estimation" / "include" / "velest" / "estimation" / "mkf_config.hpp").read_text()
    num = lambda s: int(s.replace("'", "")) / 1e6
    imu = re.search(r"imu_ns\{\{([\d']+), ([\d']+)\}\}", text)
    wheel = re.search(r"wheel_ns\{([\d']+)\}", text)
    steer = re.search(r"steering_ns\{([\d']+)\}", text)
    return {"imu1": num(imu.group(1)), "wheel": num(wheel.group(1)), "steering": num(steer.group(1))}


def check_health(bus):
    """velest's diagnostics must say, at every grid instant they report, which
    sensors were silent longer than their staleness limit, and recover when
    they return. Instants within 10 ms of a limit are not judged."""
    limits = staleness_ms()
    ids = {}
    for name, kind in (("IMU1", "imu1"), ("INVERTER_FL", "wheel"), ("INVERTER_FR", "wheel"),
                       ("INVERTER_RL", "wheel"), ("INVERTER_RR", "wheel"), ("STEERING", "steering")):
        ids[message(name)[0]] = (len(ids), limits[kind])
    arrivals = [[] for _ in ids]
    for us, cid, _, _ in sensor_records(bus):
        if cid in ids:
            arrivals[ids[cid][0]].append(us)
    arrivals = [np.array(a, dtype=np.int64) for a in arrivals]
    limit_ms = [v[1] for v in sorted(ids.values())]
    names = ["imu1_ok", "inverter_fl_ok", "inverter_fr_ok", "inverter_rl_ok", "inverter_rr_ok", "steering_ok"]
    period_us = int(PERIOD * 1e6)
    judged = false_valid = false_invalid = invalid_seen = 0
    wrong = []
    first = min(a[0] for a in arrivals)
    for instant, got in flags(bus, "VELEST_DIAG_STATUS", names):
        if instant < first + 2_000_000:
            continue  # start-up: calibration, first samples
        for j, a in enumerate(arrivals):
            k = np.searchsorted(a, instant, side="right")
            age_ms = (instant - a[k - 1]) / 1000 if k > 0 else 1e9
            if abs(age_ms - limit_ms[j]) < 10:
                continue
            want = 1 if age_ms < limit_ms[j] else 0
            judged += 1
            false_valid += want == 0 and got[j] == 1
            false_invalid += want == 1 and got[j] == 0
            invalid_seen += want == 0
            if want != got[j]:
                wrong.append("%s at the %s s cycle: reported %s, last frame %.1f ms before (limit %.0f ms)"
                             % (names[j], seconds(instant), "valid" if got[j] else "invalid", age_ms, limit_ms[j]))
    # Reporting a silent sensor valid would be unsafe: never. Reporting a
    # fresh one invalid happens when its frame reached the ring after the
    # cycle (a late receive thread; velest run counts those): at most 1%.
    ok = judged > 0 and invalid_seen > 0 and false_valid == 0 and false_invalid <= 0.01 * judged
    print("compare: health: %d sensor states judged in the diagnostics (%d silent): %d reported valid while silent,"
          " %d reported invalid while fresh (limits 0 and 1%%)%s"
          % (judged, invalid_seen, false_valid, false_invalid, "" if ok else ": FAIL"))
    for w in wrong[:10]:
        print("compare: health: " + w)
    if len(wrong) > 10:
        print("compare: health: ... and %d more" % (len(wrong) - 10))
    if invalid_seen == 0:
        print("compare: health: FAIL: no silent sensor in the capture to judge")
    return ok


def check_outage(bus):
    """The outage is in the capture, and velest's diagnostics followed it."""
    t = np.array([r[0] for r in sensor_records(bus)], dtype=np.int64)
    gap = int(np.max(np.diff(t)))
    print("compare: outage: no sensor frame for %.2f s" % (gap / 1e6))
    if gap < 1_000_000:
        print("compare: FAIL: no outage of a second in the capture")
        return False
    return check_health(bus)


def compare(bus, drive, replay_arrivals, replay_log, mode=""):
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
    common = sorted(set(run_k) & set(arr_k))
    with_log = [k for k in common if k in log_k]
    # canplayer on a loaded machine plays slower than the log's time: then one
    # offset cannot put the whole log on the bus's time, and fewer instants compare.
    sensors = [r[0] for r in sensor_records(bus)]
    drive_t = [r[0] for r in records(drive)]
    pace = (drive_t[-1] - drive_t[0]) / max(1, sensors[-1] - sensors[0])
    print("compare: velest run sent %d estimates; replay of the arrivals %d, of the log %d; %d grid instants in common"
          " with the arrivals, %d with the log too (canplayer played the log at %.0f%% of its pace)"
          % (len(run_k), len(arr_k), len(log_k), len(common), len(with_log), 100 * pace))
    failed = []
    # A starved VM skips periods (velest run counts them); what it did send must match.
    if len(common) < 0.75 * len(arr_k):
        failed.append("velest run sent estimates at %d of the %d grid instants the replay of its arrivals has"
                      " (75%% needed; see its timing report for the periods it skipped)" % (len(common), len(arr_k)))
    if not common:
        sys.exit("compare: FAIL: " + "; ".join(failed))
    a = np.array([run_k[k] for k in common])
    b = np.array([arr_k[k] for k in common])
    a_log = np.array([run_k[k] for k in with_log]).reshape(-1, 2)
    b_log = np.array([arr_k[k] for k in with_log]).reshape(-1, 2)
    c_log = np.array([log_k[k] for k in with_log]).reshape(-1, 2)
    limit_same = 0.05  # measured: 1 LSB worst, 99.9% identical (UML, loaded host)
    for i, name in enumerate(("vx", "vy")):
        lsb = sigs[name + "_mps"][3]
        same = float(np.sqrt(np.mean((a[:, i] - b[:, i]) ** 2)))
        worst = float(np.max(np.abs(a[:, i] - b[:, i])))
        identical = float(np.mean(np.abs(a[:, i] - b[:, i]) < lsb / 2))
        print("compare: %s: run vs replay of the arrivals: RMS %.4f m/s, worst %.4f (%d LSB), %.1f%% identical;"
              " limit RMS %.2f" % (name, same, worst, round(worst / lsb), 100 * identical, limit_same))
        if mode != "outage" and not same < limit_same:
            failed.append("%s: run vs replay of the arrivals RMS %.4f m/s, limit %.2f" % (name, same, limit_same))
        if len(with_log) == 0:
            print("compare: %s: no instant of the log's replay on the bus's grid: not compared" % name)
            continue
        timing = float(np.sqrt(np.mean((b_log[:, i] - c_log[:, i]) ** 2)))
        run_vs_log = float(np.sqrt(np.mean((a_log[:, i] - c_log[:, i]) ** 2)))
        print("compare: %s: run vs replay of the log: RMS %.4f m/s; effect of timing (arrivals vs log stamps)"
              " %.4f; limit %.4f" % (name, run_vs_log, timing, timing + limit_same))
        if mode != "outage" and not run_vs_log < timing + limit_same:
            failed.append("%s: run vs replay of the log RMS %.4f m/s, limit %.4f (the effect of timing + %.2f)"
                          % (name, run_vs_log, timing + limit_same, limit_same))
    if mode == "outage":
        # A starved VM also skips periods around the outage (velest run counts
        # them), so the estimates are compared above for the record only; what
        # is checked is that velest kept running and that its diagnostics said
        # which sensors were silent, when, and that they recovered.
        if not check_outage(bus):
            failed.append("the outage or velest's diagnostics of it (above)")
    elif not check_health(bus):
        failed.append("velest's diagnostics of the sensors' health (above)")
    if failed:
        sys.exit("compare: FAIL: " + "; ".join(failed))
    print("compare: ok")


if __name__ == "__main__":
    if len(sys.argv) == 5 and sys.argv[1] == "split":
        split(sys.argv[2], sys.argv[3], sys.argv[4])
    elif len(sys.argv) in (6, 7) and sys.argv[1] == "compare":
        compare(*sys.argv[2:])
    else:
        sys.exit(__doc__)
