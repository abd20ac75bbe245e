#!/usr/bin/python3
"""Per-split feature files of a dataset of drives (imported or simulated), from a dataset config.

    /usr/bin/python3 tools/import/splits.py DATASET.toml --drives DIR --out FEATURES_DIR \\
        [--features-tool build/release/tools/features/velest-features] [--car car.toml]

DATASET.toml (tools/import/README.md):

    rate_hz = 100                  # the grid of the feature files (the model's rate); default 200
    target = "reference"           # "reference": the import's reference columns (<drive>.truth.csv,
                                   #   feature columns truth.*; train with --target truth);
                                   # "pipeline": velest_eval.py targets (<targets_dir>/<drive>.target.csv,
                                   #   columns target.*; train with --target target)
    targets_dir = "eval"           # with target = "pipeline", relative to --drives
    [splits]                       # a drive, or a time range of it: "name@START-END" in seconds from its start
    train = ["drive1", "drive2", "drive3@0-120"]
    validation = ["drive3@120-"]
    test = ["drive4"]

Every entry becomes OUT/<split>_<name>[_<start>-<end>].vfeat, made by velest-features (the app's own
decode + zero-order hold) at rate_hz and cut to the range. A signal that a drive's <drive>.meta.toml
does not list under `signals` or `reference_sensors` (the import did not map it; its frame carries 0 there) is set to NaN, so
training a model on it fails loudly instead of learning from zeros. DIR/manifest.<config>.csv
(drive, split, time range; <config> is DATASET.toml's name) and DIR/manifest.csv (the same, of the
last config written) are written too, so that `velest_eval.py --dataset DIR --split test
[--manifest manifest.<config>.csv]` finds the test drives; two split configs can share DIR.
"""
import argparse
import os
import pathlib
import re
import subprocess
import sys
import tomllib

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "train"))
import velest_formats as vf  # noqa: E402

SPLITS = ("train", "validation", "test")
ENTRY = re.compile(r"^([A-Za-z0-9_.-]+?)(?:@([0-9.]*)-([0-9.]*))?$")


def fail(msg):
    sys.exit("splits: " + msg)


def read_config(path):
    try:
        with open(path, "rb") as f:
            cfg = tomllib.load(f)
    except (OSError, tomllib.TOMLDecodeError) as e:
        fail("%s: %s" % (path, e))
    known = {"rate_hz", "target", "targets_dir", "splits"}
    for k in cfg:
        if k not in known:
            fail("%s: unknown key %s (known: %s)" % (path, k, ", ".join(sorted(known))))
    if cfg.get("target", "reference") not in ("reference", "pipeline"):
        fail("%s: target must be \"reference\" or \"pipeline\"" % path)
    splits = cfg.get("splits", {})
    for k in splits:
        if k not in SPLITS:
            fail("%s: [splits].%s: not one of %s" % (path, k, ", ".join(SPLITS)))
    if not splits.get("train"):
        fail("%s: [splits].train lists no drive" % path)
    return cfg


def parse_entry(entry, path):
    m = ENTRY.match(entry)
    if not m:
        fail("%s: bad split entry \"%s\" (drive or drive@START-END)" % (path, entry))
    name, a, b = m.group(1), m.group(2), m.group(3)
    start = float(a) if a else 0.0
    end = float(b) if b else None
    if end is not None and end <= start:
        fail("%s: \"%s\": the range ends before it starts" % (path, entry))
    return name, start, end


STATE_COLUMNS = ("vx_m_s", "vy_m_s", "yaw_rate_rad_s", "ax_m_s2", "ay_m_s2")


def has_states(truth_path):
    """Does a <drive>.truth.csv have any state column (its header row after the '#' lines)?"""
    with open(truth_path) as f:
        for line in f:
            if not line.startswith("#"):
                return any(c.strip() in STATE_COLUMNS for c in line.split(","))
    return False


def read_meta(meta_path):
    if not os.path.exists(meta_path):
        return {}
    with open(meta_path, "rb") as f:
        return tomllib.load(f)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("config")
    ap.add_argument("--drives", required=True, help="folder of <drive>.log/.truth.csv/.meta.toml")
    ap.add_argument("--out", required=True, help="folder for the feature files")
    ap.add_argument("--features-tool", default="build/release/tools/features/velest-features")
    ap.add_argument("--car", help="car configuration for velest-features (default: its own)")
    a = ap.parse_args(argv)
    cfg = read_config(a.config)
    rate = float(cfg.get("rate_hz", 200.0))
    target = cfg.get("target", "reference")
    os.makedirs(a.out, exist_ok=True)
    cache = os.path.join(a.out, "whole")
    os.makedirs(cache, exist_ok=True)
    manifest, made = [], {}
    seen = {}
    for split in SPLITS:
        for entry in cfg["splits"].get(split, []):
            name, start, end = parse_entry(entry, a.config)
            for (s0, e0, sp) in seen.get(name, []):
                overlap = (end is None or s0 < end) and (e0 is None or start < e0)
                if overlap:
                    fail("%s: \"%s\" in %s overlaps %s's %s@%g-%s" % (a.config, entry, split, sp, name, s0,
                                                                     "" if e0 is None else "%g" % e0))
            seen.setdefault(name, []).append((start, end, split))
            base = os.path.join(a.drives, name)
            for ext in (".log", ".truth.csv"):
                if not os.path.exists(base + ext):
                    fail("%s: drive %s: no %s" % (a.config, name, base + ext))
            if name not in made:
                dst = os.path.join(cache, name + ".vfeat")
                cmd = [a.features_tool, "--log", base + ".log", "--out", dst, "--rate-hz", "%g" % rate]
                if has_states(base + ".truth.csv"):  # an import without [reference] columns has only t_s
                    cmd += ["--truth", base + ".truth.csv"]
                elif target == "reference":
                    fail("%s: drive %s has no reference columns (%s.truth.csv): target = \"reference\" needs them"
                         % (a.config, name, base))
                if target == "pipeline":
                    cmd += ["--target", os.path.join(a.drives, cfg.get("targets_dir", "eval"), name + ".target.csv")]
                if a.car:
                    cmd += ["--car", a.car]
                r = subprocess.run(cmd, capture_output=True, text=True)
                if r.returncode != 0:
                    fail("%s failed: %s" % (" ".join(cmd), r.stderr.strip()))
                made[name] = dst
            t = vf.read_feature_file(made[name])
            data = t.data.copy()
            meta_toml = read_meta(base + ".meta.toml")
            have = meta_toml.get("signals")  # imported drives list theirs; simulated drives have all
            if have is not None:
                have = list(have) + list(meta_toml.get("reference_sensors", []))  # network inputs too
                for i, c in enumerate(t.columns):
                    if c in vf.SIGNALS and c not in have:
                        data[:, i] = np.nan
            k = np.arange(len(data)) / t.sample_rate_hz
            keep = (k >= start - 1e-9) & ((k < end - 1e-9) if end is not None else True)
            rows = np.nonzero(keep)[0]
            if len(rows) == 0:
                fail("%s: \"%s\": no rows in that range (the drive has %.1f s)" % (a.config, entry, len(data) / rate))
            suffix = "" if (start == 0.0 and end is None) else "_%g-%s" % (start, "" if end is None else "%g" % end)
            out = os.path.join(a.out, "%s_%s%s.vfeat" % (split, name, suffix))
            meta = t.meta + "split=%s\nrange_s=%g-%s\n" % (split, start, "" if end is None else "%g" % end)
            vf.write_feature_file(out, vf.FeatureTable(t.sample_rate_hz, t.t0_s + rows[0] / t.sample_rate_hz,
                                                       t.columns, t.units, meta, data[rows]))
            print("splits: %s: %d rows (%.1f s) at %g Hz" % (out, len(rows), len(rows) / rate, rate))
            manifest.append((name, split, start, end))
    # One manifest per split config (several configs can share a folder of drives), and manifest.csv,
    # the last one written, for velest_eval.py without --manifest.
    own = os.path.join(a.drives, "manifest.%s.csv" % pathlib.Path(a.config).stem)
    for path in (own, os.path.join(a.drives, "manifest.csv")):
        with open(path, "w") as f:
            f.write("drive,split,start_s,end_s\n")  # the evaluation scores each split on its time ranges only
            for name, split, start, end in manifest:
                f.write("%s,%s,%g,%s\n" % (name, split, start, "" if end is None else "%g" % end))
    print("splits: wrote %s (velest_eval.py --manifest %s) and manifest.csv" % (own, os.path.basename(own)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
