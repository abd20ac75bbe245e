#!/usr/bin/python3
"""Probes how well a variance head could rank a trained network's errors, offline, before any format change.

The network (a weights file) runs over whole drives as the app runs it (calibrate.app_passes: from a zero
state; a mirror-trained file averaged with its mirror image). Per step it gives the errors of vx and vy against
the drives' truth, the variance the app would send, and a probe's inputs: the last GRU state of each pass, the
log of the heads' mean variance, the log of the mirror spread (or zeros) and the inputs' magnitudes in units of
their training std. Heads fitted to those inputs by the Gaussian NLL on the --train drives (drives the network
did not fit), one per --hidden (0: linear; N: two tanh layers of N), are compared with the file's own head:
each is calibrated with one factor per output on the --calibrate drives (closest to 68.3 % / 95.4 % within 1 / 2
std, as calibrate.py), then every set reports, per output, the share within 1 and 2 std, beyond 3 std, and
the rank correlation of |error| with the std (Spearman). Nothing is written: a head that ranks better still
needs a weights format that carries it (nn/include/velest/nn/weights.hpp).

    /usr/bin/python3 tools/train/variance_probe.py nn/models/rnn1.vnn --train 'fresh/*.vfeat' \\
        --calibrate 'tuning/*.vfeat' --test held-out='ho/*.vfeat' --test benchmark='bench/*.vfeat' [--hidden 0,32]

tools/train/README.md ("A variance head that ranks its errors better") has what it measured on the committed RNN-1.
"""

from __future__ import annotations

import argparse
import glob
import sys

import numpy as np
import torch

import calibrate
import velest_formats as vf

OUTPUTS = ("vx", "vy")


def drive_probe(model, features, outputs, path, warmup=200, every=1, evaluation=False):
    """(probe inputs [n, k], errors [n, 2], app variance [n, 2]) of one drive, every `every`-th step after warmup.
    A reserved held-out or benchmark drive is refused unless it is only scored (evaluation)."""
    t, x = calibrate.drive_inputs(model, features, path, "variance_probe", evaluation)
    y = np.stack([t.column(vf.TRUTH_PREFIX + o) for o in outputs], axis=1)
    io = [outputs.index(o) for o in OUTPUTS]
    passes = calibrate.app_passes(model, features, outputs, x)
    mean, heads, spread = calibrate.pass_average(passes)
    if spread is None:
        spread = np.zeros_like(mean)
    app_var = (heads + spread)[:, io]
    probe = np.concatenate([p[2] for p in passes] + [np.log(np.maximum(heads[:, io], 1e-12)),
                                                     np.log(spread[:, io] + 1e-8),
                                                     np.abs(x) / model.in_std.numpy()[None, :]], axis=1)
    err = (mean - y)[:, io]
    keep = np.zeros(len(err), bool)
    keep[warmup::every] = True
    keep &= np.all(np.isfinite(err), axis=1)
    return probe[keep], err[keep], app_var[keep]


def load_set(model, features, outputs, patterns, every, evaluation=False):
    files = sorted(f for p in patterns for f in glob.glob(p))
    if not files:
        raise SystemExit(f"variance_probe: no files match {patterns}")
    parts = [drive_probe(model, features, outputs, f, every=every, evaluation=evaluation) for f in files]
    return tuple(np.concatenate([p[i] for p in parts]) for i in range(3))


def fit_head(x, err, hidden, epochs=30, seed=1):
    """A head x -> log-variance of each error column, fitted by the Gaussian NLL; returns a predict(x) -> variance."""
    torch.manual_seed(seed)
    mu, sd = x.mean(0), x.std(0) + 1e-6
    n_in, n_out = x.shape[1], err.shape[1]
    net = (torch.nn.Linear(n_in, n_out) if hidden == 0 else
           torch.nn.Sequential(torch.nn.Linear(n_in, hidden), torch.nn.Tanh(), torch.nn.Linear(hidden, hidden),
                               torch.nn.Tanh(), torch.nn.Linear(hidden, n_out)))
    last = net if hidden == 0 else net[-1]
    with torch.no_grad():  # start at each error's mean square: the errors are far from unit variance
        last.bias.copy_(torch.tensor(np.log(np.mean(err**2, axis=0) + 1e-12), dtype=torch.float32))
    opt = torch.optim.Adam(net.parameters(), 1e-3)
    xt = torch.tensor((x - mu) / sd, dtype=torch.float32)
    e2 = torch.tensor(err**2, dtype=torch.float32)
    for _ in range(epochs):
        perm = torch.randperm(len(xt))
        for i in range(0, len(xt), 512):
            b = perm[i:i + 512]
            lv = net(xt[b])
            loss = (lv + e2[b] * torch.exp(-lv)).mean()
            opt.zero_grad()
            loss.backward()
            opt.step()

    def predict(xq):
        with torch.no_grad():
            lv = net(torch.tensor((xq - mu) / sd, dtype=torch.float32)).clamp(-30.0, 30.0)  # as the app's head
            return np.exp(lv.numpy().astype(np.float64))
    return predict


def calibration_factor(err, var):
    """The variance factor whose shares within 1 and 2 std come closest to a Gaussian's (calibrate.py's rule)."""
    return calibrate.fit_scale(err**2 / var)[0]


def spearman(a, b):
    ra, rb = np.argsort(np.argsort(a)), np.argsort(np.argsort(b))
    return float(np.corrcoef(ra, rb)[0, 1])


def scores(err, var):
    """Per column: (within 1 std %, within 2 std %, beyond 3 std %, rank correlation of |error| with std)."""
    out = []
    for k in range(err.shape[1]):
        z = np.abs(err[:, k]) / np.sqrt(var[:, k])
        out.append((100 * np.mean(z <= 1), 100 * np.mean(z <= 2), 100 * np.mean(z > 3),
                    spearman(np.abs(err[:, k]), var[:, k])))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("model")
    ap.add_argument("--train", action="append", required=True, help="drives the network did not fit (globs)")
    ap.add_argument("--calibrate", action="append", required=True, help="drives for the one factor (globs)")
    ap.add_argument("--test", action="append", default=[],
                    help="NAME=GLOB, repeatable: only scored, so reserved held-out drives may be among them")
    ap.add_argument("--hidden", default="0,32", help="probe heads: 0 linear, N two tanh layers of N")
    ap.add_argument("--every", type=int, default=2, help="every N-th step of each drive")
    ap.add_argument("--epochs", type=int, default=30)
    a = ap.parse_args(argv)
    torch.set_num_threads(1)
    from export import model_from_spec
    spec = vf.read_weights(a.model)
    if spec.var_w is None:
        raise SystemExit(f"variance_probe: {a.model} has no variance head")
    missing = [o for o in OUTPUTS if o not in spec.outputs]
    if missing:
        raise SystemExit(f"variance_probe: {a.model} has no output {','.join(missing)}")
    model = model_from_spec(spec)
    tr = load_set(model, spec.inputs, spec.outputs, a.train, a.every)
    cal = load_set(model, spec.inputs, spec.outputs, a.calibrate, a.every)
    sets = [("calibration", cal)]
    for t in a.test:
        name, _, pattern = t.partition("=")
        sets.append((name, load_set(model, spec.inputs, spec.outputs, [pattern], a.every, evaluation=True)))
    heads = [("the file's head, as the app runs it", lambda s: s[2])]
    for h in (int(v) for v in a.hidden.split(",")):
        predict = fit_head(tr[0], tr[1], h, a.epochs)
        heads.append((f"probe, {'linear' if h == 0 else f'2 x {h} tanh'}", lambda s, p=predict: p(s[0])))
    print(f"variance_probe: {len(tr[0])} training steps, {len(cal[0])} calibration steps; per output: within 1 / 2 "
          "std %, beyond 3 std %, rank correlation of |error| with std")
    print("| head | set | " + " | ".join(OUTPUTS) + " |")
    print("|---|---|" + "---|" * len(OUTPUTS))
    for label, var_of in heads:
        factors = [calibration_factor(cal[1][:, k], var_of(cal)[:, k]) for k in range(len(OUTPUTS))]
        for name, s in sets:
            sc = scores(s[1], var_of(s) * np.array(factors)[None, :])
            cells = " | ".join(f"{c1:.1f} / {c2:.1f}, {c3:.1f}, {r:.2f}" for c1, c2, c3, r in sc)
            print(f"| {label} | {name} | {cells} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
