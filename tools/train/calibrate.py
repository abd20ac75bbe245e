#!/usr/bin/python3
"""Calibrates a weights file's variance head on whole drives, as the app runs the network.

The network runs over each drive from a zero hidden state (PyTorch, the same equations as the
C++ inference); its errors against the drives' truth.<output> (or target.<output>) columns after
the first --warmup steps give z = error / predicted std. For each output one factor c on the
variance is chosen (a grid of 801 factors from 1e-4 to 1e4) so that the shares of |z| within
1 and 2 standard deviations come closest to the Gaussian 68.27% and 95.45% (sum of squared
misses); the factor goes into the file (version 2, `variance scale`). A network trained on the mirror
images (the weights file's flag) is calibrated as the app runs it: the mean of it and its mirror image,
whose variance is the factor times the mean of the two heads' plus the square of half their difference.

    /usr/bin/python3 tools/train/calibrate.py MODEL.vnn 'val/*.vfeat' [--out CALIBRATED.vnn] [--against target]

Without --out it only reports. Uses the file's present scale as the starting point (the factor
found multiplies it). --outputs vx,... fits only those outputs and keeps the others' present scale:
tools/reproduce.sh fits vx on the car file's drives alone, because the speed's own scale (the wheels'
mean radius), which randomised cars are off in, has its own term in the app's std
(estimation/include/velest/estimation/wheel_radius.hpp).
"""

from __future__ import annotations

import argparse
import glob
import sys

import numpy as np
import torch

import velest_formats as vf

GAUSS_1, GAUSS_2 = 0.682689, 0.954500


def drive_inputs(model, features, path, tool="calibrate", evaluation=False):
    """(feature table, raw inputs [steps, n_in] float32) of one drive. A reserved held-out or benchmark drive is
    refused unless it is only scored (evaluation). Inputs not there yet (the first samples, inside the
    warm-up) are the training mean, as train.py's whole-drive validation does (the app holds the network's
    state over them instead)."""
    t = vf.read_feature_file(path)
    if not evaluation:
        vf.refuse_reserved(path, t, tool)
    x = np.stack([t.column(f) for f in features], axis=1).astype(np.float32)
    return t, np.where(np.isfinite(x), x, model.in_mean.numpy()[None, :])


def app_passes(model, features, outputs, x):
    """The network over one drive's raw inputs x [steps, n_in] from a zero state, as the app runs it: a list of
    (mean, variance, last GRU state) [steps, ...] numpy arrays (variance None without a variance head),
    physical units, the model's present scale. A network trained on the mirror images (model.mirror_trained)
    has a second pass, on the drive's mirror image (velest_formats.mirror_map: lateral signals negated, left
    and right swapped), its mean and variance mapped back (app::EstimatorConfig::gru_mirror_average averages
    the two)."""
    runs = [(x, None, None)]
    if model.mirror_trained:
        pi, si = vf.mirror_map(list(features))
        po, so = vf.mirror_map(list(outputs))
        runs.append((x[:, pi] * si, po, so))
    passes = []
    with torch.no_grad():
        for xx, po, so in runs:
            mean, var, state = (None if v is None else v[0].numpy()
                                for v in model.forward_dist_state(torch.from_numpy(xx)[None]))
            if po is not None:
                mean, var = mean[:, po] * so, (None if var is None else var[:, po])
            passes.append((mean, var, state))
    return passes


def drive_errors(model, features, path, outputs, warmup, against):
    """(errors, variances, spread) [steps, n_out] of one drive, physical units, the model's present scale.

    As the app runs it (app_passes): a network trained on the mirror images has the mean of its two passes as
    its estimate; `variances` is then the mean of the two heads' variances, which var_scale scales, and
    `spread` (a - b)^2 / 4, which it does not: the app's variance is var_scale * variances + spread. Otherwise
    spread is None."""
    t, x = drive_inputs(model, features, path)
    prefix = vf.TRUTH_PREFIX if against == "truth" and t.has(vf.TRUTH_PREFIX + outputs[0]) else vf.TARGET_PREFIX
    y = np.stack([t.column(prefix + o) for o in outputs], axis=1)
    mean, var, spread = pass_average(app_passes(model, features, outputs, x))
    return (mean - y)[warmup:], var[warmup:], None if spread is None else spread[warmup:]


def pass_average(passes):
    """(estimate, heads' variance, spread) of app_passes' passes as the app combines them: one pass is itself
    (spread None); two are their mean, the mean of their variances and (a - b)^2 / 4."""
    mean, var, _ = passes[0]
    if len(passes) == 1:
        return mean, var, None
    b, vb, _ = passes[1]
    return (mean + b) / 2, (var + vb) / 2, (mean - b) ** 2 / 4


def fit_scale(z2: np.ndarray) -> tuple[float, float, float]:
    """The variance factor c whose coverage at 1 and 2 sigma is closest to Gaussian; (c, cov1, cov2)."""
    z2 = np.sort(z2[np.isfinite(z2)])
    best = (float("inf"), 1.0, 0.0, 0.0)
    for c in np.logspace(-4, 4, 801):
        c1 = np.searchsorted(z2, c, side="right") / len(z2)
        c2 = np.searchsorted(z2, 4 * c, side="right") / len(z2)
        miss = (c1 - GAUSS_1) ** 2 + (c2 - GAUSS_2) ** 2
        if miss < best[0]:
            best = (miss, float(c), float(c1), float(c2))
    return best[1], best[2], best[3]


def fit_scale_spread(e2: np.ndarray, v: np.ndarray, spread: np.ndarray) -> tuple[float, float, float]:
    """As fit_scale for a variance c * v + spread (the mirror average's): (c, cov1, cov2)."""
    ok = np.isfinite(e2) & np.isfinite(v) & np.isfinite(spread)
    e2, v, spread = e2[ok], v[ok], spread[ok]
    best = (float("inf"), 1.0, 0.0, 0.0)
    for c in np.logspace(-4, 4, 801):
        w = c * v + spread
        c1, c2 = float(np.mean(e2 <= w)), float(np.mean(e2 <= 4 * w))
        miss = (c1 - GAUSS_1) ** 2 + (c2 - GAUSS_2) ** 2
        if miss < best[0]:
            best = (miss, float(c), c1, c2)
    return best[1], best[2], best[3]


def fit_model(model, features, files, outputs, warmup=200, against="truth", only=None):
    """Scales (the model's var_scale times the factors found) and a report; the model is not changed.
    only: the outputs to fit (None: all); the others keep factor 1. A network trained on the mirror
    images is fitted as the app runs it, averaged with its mirror image (drive_errors)."""
    z2 = [[] for _ in outputs]
    e2, var, spread = ([[] for _ in outputs] for _ in range(3))  # the mirror average's (drive_errors)
    for f in files:
        e, v, sp = drive_errors(model, features, f, outputs, warmup, against)
        for k in range(len(outputs)):
            ok = np.isfinite(e[:, k])
            z2[k].append(e[ok, k] ** 2 / (v[ok, k] if sp is None else v[ok, k] + sp[ok, k]))
            if sp is not None:
                e2[k].append(e[ok, k] ** 2)
                var[k].append(v[ok, k])
                spread[k].append(sp[ok, k])
    lines, factors = [], []
    for k, o in enumerate(outputs):
        if only is not None and o not in only:
            factors.append(1.0)
            continue
        zz = np.concatenate(z2[k])
        before1, before2 = float(np.mean(zz <= 1)), float(np.mean(zz <= 4))
        if spread[k]:
            c, c1, c2 = fit_scale_spread(np.concatenate(e2[k]), np.concatenate(var[k]), np.concatenate(spread[k]))
        else:
            c, c1, c2 = fit_scale(zz)
        factors.append(c)
        lines.append(f"calibrate: {o}: variance x {c:.3g}: within 1/2 std {100 * before1:.1f}%/{100 * before2:.1f}% "
                     f"-> {100 * c1:.1f}%/{100 * c2:.1f}% ({len(zz)} steps of {len(files)} drives, {against})")
    scales = model.var_scale.numpy().astype(np.float64) * np.array(factors)
    return scales, "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("model")
    ap.add_argument("drives", nargs="+", help="feature files (globs)")
    ap.add_argument("--out")
    ap.add_argument("--against", choices=("truth", "target"), default="truth")
    ap.add_argument("--warmup", type=int, default=200)
    ap.add_argument("--outputs", help="comma-separated outputs to fit (default: all); the others keep their scale")
    a = ap.parse_args(argv)
    torch.set_num_threads(1)
    from export import model_from_spec
    spec = vf.read_weights(a.model)
    if spec.var_w is None:
        raise SystemExit(f"calibrate: {a.model} has no variance head (train with --loss nll or beta_nll)")
    model = model_from_spec(spec)
    files = sorted(f for p in a.drives for f in glob.glob(p))
    if not files:
        raise SystemExit(f"calibrate: no files match {a.drives}")
    only = None
    if a.outputs:
        only = set(a.outputs.split(","))
        unknown = sorted(only - set(spec.outputs))
        if unknown:
            raise SystemExit(f"calibrate: --outputs {','.join(unknown)}: not among {a.model}'s outputs {spec.outputs}")
    scales, report = fit_model(model, spec.inputs, files, spec.outputs, a.warmup, a.against, only)
    print(report)
    if a.out:
        spec.var_scale = scales.astype(np.float32)
        vf.write_weights(a.out, spec)
        print(f"calibrate: wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
