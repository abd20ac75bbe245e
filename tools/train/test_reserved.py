#!/usr/bin/env python3
"""Reserved (held-out, benchmark) drives never reach training, end to end:
`velest-sim drive` refuses a reserved seed (naming the benchmark's seeds) unless
--heldout says the drive is one of velest's own held-out drives; such a drive's
truth and meta files say reserved = true, velest-features copies the mark into
the feature file's meta, and train.py refuses the file, in --data and --val
alike, while it loads an ordinary drive. The reserved seeds come from velest-sim
(`velest-sim reserved`), not from a list here.

  test_reserved.py <velest-sim> <velest-features>      (exit 0: ok)
"""
from __future__ import annotations

import pathlib
import subprocess
import sys
import tempfile

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import train  # noqa: E402
import velest_formats as vf  # noqa: E402


def main() -> int:
    sim, features = sys.argv[1], sys.argv[2]
    failures = []
    # the held-out and benchmark sets as velest-sim gives them: first drive seed, first track seed, size
    held_seed, held_track, _ = (int(v) for v in subprocess.check_output([sim, "reserved", "heldout"], text=True).split())
    bench_seed, bench_track, _ = (int(v) for v in
                                  subprocess.check_output([sim, "reserved", "benchmark"], text=True).split())
    with tempfile.TemporaryDirectory() as d:
        tmp = pathlib.Path(d)
        common = ["--track", "autocross", "--duration", "4"]
        for what, extra in (("seed", ["--seed", str(bench_seed)]), ("track seed", ["--track-seed", str(bench_track)]),
                            ("variation seed", ["--vary", str(bench_seed + 1)])):
            r = subprocess.run([sim, "drive", "--out", str(tmp / "refused"), *common, *extra],
                               capture_output=True, text=True)
            if r.returncode == 0 or f"drive refused's {what}" not in r.stderr or "benchmark's" not in r.stderr:
                failures.append(f"velest-sim drive {' '.join(extra)}: exit {r.returncode}, expected a refusal "
                                f"naming the {what} and the benchmark: {r.stderr.strip()}")
        if (tmp / "refused.log").exists():
            failures.append("a refused drive wrote its files")
        subprocess.run([sim, "drive", "--out", str(tmp / "held"), *common, "--seed", str(held_seed), "--track-seed",
                        str(held_track), "--heldout"], check=True, capture_output=True)
        subprocess.run([sim, "drive", "--out", str(tmp / "free"), *common, "--seed", "5", "--track-seed", "6"],
                       check=True, capture_output=True)
        for name, want in (("held", "true"), ("free", "false")):
            meta = (tmp / f"{name}.meta.toml").read_text()
            truth_head = (tmp / f"{name}.truth.csv").read_text()[:400]
            if f"\nreserved = {want}\n" not in meta:
                failures.append(f"{name}.meta.toml lacks 'reserved = {want}':\n{meta}")
            if f"# reserved: {want}\n" not in truth_head:
                failures.append(f"{name}.truth.csv lacks '# reserved: {want}':\n{truth_head}")
            subprocess.run([features, "--log", str(tmp / f"{name}.log"), "--truth", str(tmp / f"{name}.truth.csv"),
                            "--out", str(tmp / f"{name}.vfeat")], check=True, capture_output=True)
            t = vf.read_feature_file(tmp / f"{name}.vfeat")
            if t.meta_fields().get("reserved") != want or t.reserved() != (want == "true"):
                failures.append(f"{name}.vfeat meta: {t.meta!r}, expected reserved={want}")
        base = ["--target", "truth", "--window", "200", "--stride", "100", "--warmup", "50", "--epochs", "1",
                "--quiet", "--arch", "8"]
        for label, files in (("--data", ["--data", str(tmp / "held.vfeat")]),
                             ("--val", ["--data", str(tmp / "free.vfeat"), "--val", str(tmp / "held.vfeat")])):
            try:
                train.build_dataset(train.parse_args(files + base + ["--out", str(tmp / "run")]))
                failures.append(f"train.py accepted the reserved drive as {label}")
            except SystemExit as e:
                msg = str(e.code)
                if "held.vfeat" not in msg or "reserved held-out or benchmark" not in msg:
                    failures.append(f"train.py {label}: the refusal does not name the file and why: {msg}")
                else:
                    print(f"test_reserved: {label}: {msg}")
        rate, x, _ = train.load_drive(str(tmp / "free.vfeat"), vf.PAPER_FEATURES, ["vx", "vy"], "truth")
        if len(x) == 0 or rate != 200.0:
            failures.append(f"the ordinary drive loaded {len(x)} rows at {rate} Hz")
    for f in failures:
        print("test_reserved: FAIL: " + f)
    if not failures:
        print("test_reserved: ok")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
