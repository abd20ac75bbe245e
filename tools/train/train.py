#!/usr/bin/python3
"""Trains velest's GRU network on feature files (*.vfeat) and exports a weights file.

The paper's recipe (Srinivasan et al. 2020, Sec. III-C/IV-B): input and output
normalisation, windows whose first 200 steps only warm the hidden state up and
are excluded from the RMSE loss, Adam at 5e-4, gradient clipping by global
norm, 7.5% output dropout, early stopping on the validation split. RNN-1 (one
GRU layer of 64) or RNN-2 (two of 32); candidate activation tanh or leaky-ReLU.
The defaults are that recipe; the committed models add a cosine learning-rate
decay, a smaller batch and a per-output loss (tools/reproduce.sh, README.md).

    /usr/bin/python3 tools/train/train.py --data 'data/train/*.vfeat' --val 'data/val/*.vfeat' \\
        --arch rnn1 --activation leaky_relu --out out/rnn1

Inputs are chosen by name (--features paper|all|a,b,c), outputs likewise
(--outputs all|vy,...); the targets are the feature files' target.<output>
columns (the reference pipeline) or truth.<output> (--target truth). Without
--val, the last --val-fraction of every drive is the validation split (a split
by time range). A fixed --seed reproduces a run (on the CPU bit for bit).
A feature file whose meta says reserved=true (one of velest's held-out or
benchmark drives: velest-sim marks them, velest-features copies the mark) is
refused, in --data and in --val alike.

Writes OUT/model.vnn (the best validation epoch), OUT/best.pt, OUT/last.pt
(checkpoints; --resume OUT/last.pt continues) and OUT/history.csv.

The network's own uncertainty: --loss nll (Gaussian negative log-likelihood)
or --loss beta_nll (the same, each step weighted by its predicted variance to
the power --beta, so that hard steps do not starve the mean; beta 0 is plain
NLL) trains a second dense head that gives each output's log-variance. Early
stopping then uses the validation NLL, and the exported file's variance is
calibrated on the validation drives (calibrate.py: one factor per output, so
that the share of errors within 1 and 2 standard deviations comes closest to
68.3% and 95.4%). --init MODEL.vnn starts from a weights file (its inputs,
outputs, shape and normalisation; a variance head is added if it has none),
e.g. to fine-tune the committed models with a variance head; with
--freeze-mean only the variance head trains, and the GRU layers and the mean
head stay the starting file's bit for bit (the committed models' variance heads
were trained so: tools/train/README.md says why).

Distributed: under torchrun (torch.distributed.run) with several processes, on
one machine or many, train.py trains one model with PyTorch's
DistributedDataParallel (--backend auto: NCCL when the processes have GPUs,
else gloo). --batch stays the global batch: every process draws the same
permutation, takes every WORLD_SIZE-th window of each batch, and the loss is the
global batch's (its sums all-reduced), so the run follows the one-process run at
the same batch (tools/train/test_distributed.py). Rank 0 writes the files.

    torchrun --standalone --nproc_per_node 2 tools/train/train.py --data ... --out out/rnn1
"""

from __future__ import annotations

import argparse
import glob
import math
import os
import pathlib
import sys
import time

# Fast CPU settings (shared/notes/measured-here.md): large malloc thresholds
# avoid page-fault storms; they only take effect at process start, so re-exec.
_ENV = {"MALLOC_MMAP_THRESHOLD_": "4294967296", "MALLOC_TRIM_THRESHOLD_": "4294967296", "OPENBLAS_NUM_THREADS": "1"}
if __name__ == "__main__" and any(os.environ.get(k) != v for k, v in _ENV.items()) and "VELEST_NO_REEXEC" not in os.environ:
    os.environ.update(_ENV)
    os.environ["VELEST_NO_REEXEC"] = "1"
    os.execv(sys.executable, [sys.executable] + sys.argv)

import numpy as np
import torch

import velest_formats as vf
from export import export
from model import make_model, model_from_checkpoint

ARCHS = {"rnn1": [64], "rnn2": [32, 32]}


def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", action="append", required=True, help="feature files (glob; repeatable)")
    ap.add_argument("--val", action="append", default=[], help="validation feature files (glob; repeatable)")
    ap.add_argument("--val-fraction", type=float, default=0.15, help="without --val: last fraction of each drive")
    ap.add_argument("--features", default="paper", help="paper | all | comma-separated signal names")
    ap.add_argument("--outputs", default="all", help="all | comma-separated of vx,vy,yaw_rate,ax,ay")
    ap.add_argument("--target", choices=("target", "truth"), default="target")
    ap.add_argument("--arch", default="rnn1", help="rnn1 | rnn2 | hidden sizes, e.g. 48 or 32,32")
    ap.add_argument("--activation", choices=("tanh", "leaky_relu"), default="leaky_relu")
    ap.add_argument("--slope", type=float, default=0.2, help="leaky-ReLU negative slope (TensorFlow's default)")
    ap.add_argument("--window", type=int, default=500, help="steps per training window")
    ap.add_argument("--stride", type=int, default=100)
    ap.add_argument("--warmup", type=int, default=200, help="steps excluded from the loss")
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--lr", type=float, default=5e-4, help="Adam's learning rate (the start of --lr-schedule)")
    ap.add_argument("--lr-schedule", choices=("constant", "cosine"), default="constant",
                    help="cosine: from --lr down to --lr-min over --epochs, per optimiser step")
    ap.add_argument("--lr-min", type=float, default=1e-5)
    ap.add_argument("--augment-freeze", type=float, default=0.0,
                    help="share of training windows in which one sensor (an IMU, an inverter, the steering) "
                         "freezes at its value of a random step until the window's end")
    ap.add_argument("--augment-mirror", type=float, default=0.0,
                    help="share of training windows replaced by their left-right mirror image (the same car "
                         "driven through the mirrored track: lateral signals negated, left and right swapped)")
    ap.add_argument("--loss", choices=("rmse", "output_rmse", "nll", "beta_nll"), default="rmse",
                    help="rmse: one RMSE over all normalised outputs; output_rmse: the mean of the outputs' RMSEs "
                         "(each output weighs in by its own error, so vy does not drown the others); nll: Gaussian "
                         "negative log-likelihood with a variance head; beta_nll: NLL weighted by variance^--beta")
    ap.add_argument("--beta", type=float, default=0.5, help="beta_nll: the exponent of the variance weight")
    ap.add_argument("--init", help="a weights file (*.vnn) to start from: its inputs, outputs, shape and "
                                   "normalisation replace --features, --outputs, --arch, --activation")
    ap.add_argument("--freeze-mean", action="store_true",
                    help="with --loss nll|beta_nll: train only the variance head (GRU layers and mean head fixed)")
    ap.add_argument("--calibrate-on", choices=("truth", "target"), default="truth",
                    help="variance calibration against the validation drives' truth.* columns (else target.*)")
    ap.add_argument("--clip", type=float, default=1.0, help="gradient clipping: max global norm")
    ap.add_argument("--dropout", type=float, default=0.075)
    ap.add_argument("--epochs", type=int, default=200)
    ap.add_argument("--val-mode", choices=("windows", "drives"), default="windows",
                    help="validation loss over the windows (as the training loss) or over whole drives, "
                         "each one sequence from its start to its end (as the app runs the network)")
    ap.add_argument("--patience", type=int, default=20, help="early stopping: epochs without a better validation")
    ap.add_argument("--max-minutes", type=float, default=0.0,
                    help="wall-time limit of the training (0: none): no epoch is started that the last one's "
                         "duration says would end past it (at least one runs); the best epoch so far is exported")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--device", default="auto", help="auto | cpu | cuda")
    ap.add_argument("--backend", choices=("auto", "gloo", "nccl"), default="auto",
                    help="under torchrun: the process group's backend (auto: nccl on GPUs, else gloo)")
    ap.add_argument("--out", required=True)
    ap.add_argument("--resume", help="a last.pt checkpoint to continue from")
    ap.add_argument("--quiet", action="store_true", help="one line per epoch, no progress bar")
    a = ap.parse_args(argv)
    a.features = vf.resolve_features(a.features)
    a.outputs = vf.resolve_outputs(a.outputs)
    a.hidden = ARCHS.get(a.arch) or [int(h) for h in a.arch.split(",")]
    a.variance = a.loss in ("nll", "beta_nll")
    if a.freeze_mean and not a.variance:
        ap.error("--freeze-mean needs --loss nll or beta_nll")
    if a.loss == "nll":
        a.beta = 0.0
    if a.init:
        init = vf.read_weights(a.init)
        a.features, a.outputs, a.hidden = list(init.inputs), list(init.outputs), list(init.hidden)
        a.activation, a.slope = init.activation, init.leaky_slope
    if a.warmup >= a.window:
        ap.error("--warmup must be shorter than --window")
    if not 0.0 <= a.augment_mirror <= 1.0:
        ap.error("--augment-mirror must be a share between 0 and 1")
    if not a.max_minutes >= 0:
        ap.error("--max-minutes must be 0 (no limit) or positive")
    return a


def expand(patterns) -> list[str]:
    files = []
    for p in patterns:
        hits = sorted(glob.glob(p))
        if not hits:
            raise SystemExit(f"train: no files match {p}")
        files += hits
    return files


def load_drive(path, features, outputs, target):
    t = vf.read_feature_file(path)
    vf.refuse_reserved(path, t, "train")
    missing = [f for f in features if not t.has(f)]
    prefix = vf.TARGET_PREFIX if target == "target" else vf.TRUTH_PREFIX
    missing += [prefix + o for o in outputs if not t.has(prefix + o)]
    if missing:
        raise SystemExit(f"train: {path} lacks the columns {missing} (has {t.columns})")
    x = np.stack([t.column(f) for f in features], axis=1)
    y = np.stack([t.column(prefix + o) for o in outputs], axis=1)
    return t.sample_rate_hz, x.astype(np.float32), y.astype(np.float32)


def windows(x, y, window, stride):
    """[N, window, .] windows without NaN."""
    xs, ys = [], []
    for s in range(0, len(x) - window + 1, stride):
        wx, wy = x[s : s + window], y[s : s + window]
        if np.isfinite(wx).all() and np.isfinite(wy).all():
            xs.append(wx)
            ys.append(wy)
    if not xs:
        return np.zeros((0, window, x.shape[1]), np.float32), np.zeros((0, window, y.shape[1]), np.float32)
    return np.stack(xs), np.stack(ys)


def build_dataset(a):
    train_files, val_files = expand(a.data), expand(a.val) if a.val else []
    rates = set()
    train_parts, val_parts = [], []
    for f in train_files:
        rate, x, y = load_drive(f, a.features, a.outputs, a.target)
        rates.add(rate)
        if val_files:
            train_parts.append((x, y))
        else:  # split by time range: the last val_fraction of every drive validates
            cut = int(len(x) * (1 - a.val_fraction))
            train_parts.append((x[:cut], y[:cut]))
            val_parts.append((x[cut:], y[cut:]))
    for f in val_files:
        rate, x, y = load_drive(f, a.features, a.outputs, a.target)
        rates.add(rate)
        val_parts.append((x, y))
    if len(rates) != 1:
        raise SystemExit(f"train: the drives have different sample rates {sorted(rates)}")
    cat_x = np.concatenate([p[0] for p in train_parts])
    cat_y = np.concatenate([p[1] for p in train_parts])
    norm = {
        "in_mean": np.nanmean(cat_x, axis=0), "in_std": np.maximum(np.nanstd(cat_x, axis=0), 1e-6),
        "out_mean": np.nanmean(cat_y, axis=0), "out_std": np.maximum(np.nanstd(cat_y, axis=0), 1e-6),
    }
    if a.init:  # the starting weights mean something only with their own normalisation
        init = vf.read_weights(a.init)
        norm.update(in_mean=init.input_mean, in_std=init.input_std, out_mean=init.output_mean,
                    out_std=init.output_std)
    # the inputs' range in the training data: the app skips the network's update outside it
    ranges = {"in_min": np.nanmin(cat_x, axis=0), "in_max": np.nanmax(cat_x, axis=0)}
    if a.augment_mirror > 0:  # the mirrored windows are training data too
        perm, sign = vf.mirror_map(a.features)
        lo, hi = np.where(sign > 0, ranges["in_min"][perm], -ranges["in_max"][perm]), \
            np.where(sign > 0, ranges["in_max"][perm], -ranges["in_min"][perm])
        ranges = {"in_min": np.minimum(ranges["in_min"], lo), "in_max": np.maximum(ranges["in_max"], hi)}
    tw = [windows(x, y, a.window, a.stride) for x, y in train_parts]
    vw = [windows(x, y, a.window, a.stride) for x, y in val_parts]
    tx, ty = np.concatenate([w[0] for w in tw]), np.concatenate([w[1] for w in tw])
    vx, vy = np.concatenate([w[0] for w in vw]), np.concatenate([w[1] for w in vw])
    if len(tx) == 0 or len(vx) == 0:
        raise SystemExit(f"train: {len(tx)} training and {len(vx)} validation windows of {a.window} steps: "
                         "need at least one of each (shorter --window or more data)")
    nx = lambda v: (v - norm["in_mean"]) / norm["in_std"]  # noqa: E731
    ny = lambda v: (v - norm["out_mean"]) / norm["out_std"]  # noqa: E731
    # whole validation drives as the app runs them: one sequence each, the hidden state never reset
    # (missing inputs at the mean, i.e. 0 once normalised; steps without a target are not scored)
    val_drives = [(torch.from_numpy(np.nan_to_num(nx(x))).float(), torch.from_numpy(ny(y)).float()) for x, y in val_parts]
    return (rates.pop(), norm, torch.from_numpy(nx(tx)).float(), torch.from_numpy(ny(ty)).float(),
            torch.from_numpy(nx(vx)).float(), torch.from_numpy(ny(vy)).float(), len(train_files), len(val_files),
            val_drives, ranges, val_files)


# The signals that one CAN source sends: a frozen or silent source holds all of
# them at their last value (the zero-order hold), which --augment-freeze imitates.
SENSOR_GROUPS = {
    "imu1": ("imu1_ax", "imu1_ay", "imu1_yaw_rate"),
    "imu2": ("imu2_ax", "imu2_ay", "imu2_yaw_rate"),
    "inverter_fl": ("torque_fl", "wheel_speed_fl"),
    "inverter_fr": ("torque_fr", "wheel_speed_fr"),
    "inverter_rl": ("torque_rl", "wheel_speed_rl"),
    "inverter_rr": ("torque_rr", "wheel_speed_rr"),
    "steering": ("steering_angle",),
}


def freeze_groups(features) -> list[list[int]]:
    """Column indices of each sensor's signals among the features (sensors without one left out)."""
    groups = []
    for signals in SENSOR_GROUPS.values():
        cols = [features.index(s) for s in signals if s in features]
        if cols:
            groups.append(cols)
    return groups


def augment_freeze(xb, share, groups, gen) -> None:
    """In place: in about `share` of the windows one sensor's columns hold from a random step on."""
    n, t, _ = xb.shape
    hit = torch.rand(n, generator=gen) < share
    which = torch.randint(len(groups), (n,), generator=gen)
    # a start before the window (half of a window at most) freezes all of it: the network
    # also learns to ignore a sensor that froze long ago, not only the moment it freezes
    start = (torch.randint(t + t // 2, (n,), generator=gen) - t // 2).clamp_min(0)
    for i in torch.nonzero(hit).flatten().tolist():
        cols, s = groups[which[i]], int(start[i])
        xb[i, s:, cols] = xb[i, s, cols]


# The left-right mirror image of a drive is a drive too (nn/include/velest/nn/features.hpp's kMirror* tables,
# vf.MIRROR_NEGATED and vf.MIRROR_SWAPPED here): lateral signals change sign, left and right swap. --augment-mirror
# trains on it, which doubles the corners of each hand and evens out the tracks' left/right balance, and the
# weights file then says so (vf.WeightsSpec.mirror_trained): the app averages such a network with its mirror image.
def mirror_affine(names, mean, std):
    """(perm, scale, shift) of the mirror image in normalised units: x'[j] = scale[j] * x[perm[j]] + shift[j]."""
    perm, sign = vf.mirror_map(names)
    mean, std = np.asarray(mean, np.float32), np.asarray(std, np.float32)
    scale = sign * std[perm] / std
    shift = (sign * mean[perm] - mean) / std
    return torch.from_numpy(perm), torch.from_numpy(scale.astype(np.float32)), torch.from_numpy(shift.astype(np.float32))


def augment_mirror(xb, yb, share, mx, my, gen) -> None:
    """In place: about `share` of the windows become their mirror image (inputs and targets alike)."""
    hit = torch.nonzero(torch.rand(len(xb), generator=gen) < share).flatten()
    if len(hit) == 0:
        return
    for b, (perm, scale, shift) in ((xb, mx), (yb, my)):
        b[hit] = b[hit][:, :, perm] * scale + shift


def rmse_after_warmup(pred, target, warmup, per_output=False):
    """The paper's loss: RMSE (normalised outputs) of the steps after the warm-up, over all
    outputs together, or (per_output) the mean of each output's own RMSE."""
    se = (pred[:, warmup:] - target[:, warmup:]) ** 2
    if per_output:
        return torch.sqrt(se.mean(dim=(0, 1))).mean()
    return torch.sqrt(se.mean())


def gaussian_nll_after_warmup(mean, log_var, target, warmup, beta=0.0):
    """Gaussian negative log-likelihood (normalised outputs, constant dropped) of the steps after the
    warm-up, averaged over steps and outputs; beta > 0: each term weighted by the predicted variance
    to the power beta, the weight held constant in the gradient (beta-NLL, Seitzer et al. 2022)."""
    m, s, y = mean[:, warmup:], log_var[:, warmup:].clamp(-20.0, 20.0), target[:, warmup:]
    nll = 0.5 * (s + (y - m) ** 2 * torch.exp(-s))
    if beta > 0:
        nll = nll * torch.exp(beta * s.detach())
    return nll.mean()


class Progress:
    def __init__(self, quiet, silent=False):
        self.tty = sys.stderr.isatty() and not quiet and not silent
        self.silent = silent  # another process than rank 0 of a distributed run: prints nothing

    def batch(self, epoch, epochs, i, n, loss):
        if self.tty:
            filled = int(30 * i / n)
            sys.stderr.write(f"\rquepoch {epoch}/{epochs} [{'#' * filled}{'.' * (30 - filled)}] {i}/{n} "
                             f"loss {loss:.4f}".replace("quepoch", "epoch"))
            sys.stderr.flush()

    def epoch(self, text):
        if self.tty:
            sys.stderr.write("\r" + " " * 78 + "\r")
        if not self.silent:
            print(text, flush=True)


def evaluate(model, vx, vy, warmup, batch, device):
    model.eval()
    total, count = 0.0, 0
    per_out = torch.zeros(vy.shape[2])
    with torch.no_grad():
        for s in range(0, len(vx), batch):
            xb, yb = vx[s : s + batch].to(device), vy[s : s + batch].to(device)
            p = model.forward_normalised(xb)
            se = ((p[:, warmup:] - yb[:, warmup:]) ** 2).cpu()
            total += se.sum().item()
            count += se.numel()
            per_out += se.sum(dim=(0, 1))
    n_steps = count / vy.shape[2]
    return math.sqrt(total / count), torch.sqrt(per_out / n_steps).numpy()


def evaluate_drives(model, drives, warmup, device, nll_out=None):
    """Per-output RMSE (normalised) over whole drives, each run from a zero state to its end in one
    sequence, the first `warmup` steps and steps without a target left out: what the app does.
    With a variance head and a list `nll_out`, appends the drives' mean Gaussian NLL to it."""
    model.eval()
    n_out = drives[0][1].shape[1]
    sse, count = torch.zeros(n_out, dtype=torch.float64), torch.zeros(n_out, dtype=torch.float64)
    nll_sum = torch.zeros((), dtype=torch.float64)
    longest = max(len(x) for x, _ in drives)
    with torch.no_grad():  # one padded batch; padding comes after each drive's end, so it changes nothing
        xb = torch.zeros(len(drives), longest, drives[0][0].shape[1])
        for i, (x, _) in enumerate(drives):
            xb[i, : len(x)] = x
        p, s = model.forward_normalised_dist(xb.to(device))
        p = p.cpu()
        s = s.cpu().clamp(-20.0, 20.0) if s is not None else None
        for i, (_, y) in enumerate(drives):
            e = p[i, warmup : len(y)] - y[warmup:]
            ok = torch.isfinite(e)
            e0 = torch.where(ok, e, torch.zeros(())).double()
            sse += e0.pow(2).sum(0)
            count += ok.double().sum(0)
            if s is not None:
                si = s[i, warmup : len(y)].double()
                nll_sum += torch.where(ok, 0.5 * (si + e0.pow(2) * torch.exp(-si)), torch.zeros((), dtype=torch.float64)).sum()
    per = torch.sqrt(sse / count.clamp_min(1)).numpy()
    if nll_out is not None and s is not None:
        nll_out.append(float(nll_sum / count.sum().clamp_min(1)))
    return math.sqrt(float((sse.sum() / count.sum().clamp_min(1)).item())), per


class Distributed:
    """The process group under torchrun (WORLD_SIZE > 1), or a single process (world 1, rank 0)."""

    def __init__(self, a):
        self.world = int(os.environ.get("WORLD_SIZE", "1"))
        self.rank = int(os.environ.get("RANK", "0"))
        self.local_rank = int(os.environ.get("LOCAL_RANK", "0"))
        self.on = self.world > 1
        self.dev = torch.device("cpu")
        if self.on:
            import torch.distributed as dist
            cuda = a.device != "cpu" and torch.cuda.is_available()
            backend = a.backend if a.backend != "auto" else ("nccl" if cuda else "gloo")
            if backend == "nccl" and not cuda:
                raise SystemExit("train: --backend nccl needs CUDA GPUs")
            if cuda:
                torch.cuda.set_device(self.local_rank)
            dist.init_process_group(backend)
            self.dist, self.backend = dist, backend

    def device(self, a):
        if a.device == "auto" and torch.cuda.is_available():
            self.dev = torch.device("cuda", self.local_rank) if self.on else torch.device("cuda")
        else:
            self.dev = torch.device("cpu" if a.device == "auto" else a.device)
        return self.dev

    def shard(self, idx):
        """This process's part of a global batch: every world-th index from its rank."""
        return idx[self.rank :: self.world]

    def sum(self, t):
        """The tensor summed over every process (a detached copy)."""
        t = t.detach().clone().to(self.dev)
        if self.on:
            self.dist.all_reduce(t)
        return t

    def barrier(self):
        if self.on:
            self.dist.barrier()

    def close(self):
        if self.on:
            self.dist.destroy_process_group()


class _Forward(torch.nn.Module):
    """The normalised forward pass as forward(), so that DistributedDataParallel's hooks see it."""

    def __init__(self, model, variance):
        super().__init__()
        self.model, self.variance = model, variance

    def forward(self, x):
        return self.model.forward_normalised_dist(x) if self.variance else self.model.forward_normalised(x)


def distributed_loss(a, step, xb, yb, n_valid, dd):
    """The global batch's loss from this process's part of it: (the value, the same on every process;
    a surrogate whose gradient, averaged over the processes as DistributedDataParallel does, is the
    gradient of that value). The losses are functions of sums over the batch, so the sums are
    all-reduced. `n_valid`: how many of xb's windows belong to the batch (0: xb is one stand-in window,
    so that this process still joins the all-reduce of the gradients)."""
    w = a.warmup
    weight = 1.0 if n_valid else 0.0
    if a.variance:
        mean, log_var = step(xb)
        m, lv, y = mean[:, w:], log_var[:, w:].clamp(-20.0, 20.0), yb[:, w:]
        nll = 0.5 * (lv + (y - m) ** 2 * torch.exp(-lv))
        if a.beta > 0:
            nll = nll * torch.exp(a.beta * lv.detach())
        local = weight * nll.sum()
        totals = dd.sum(torch.stack([local.double(), torch.tensor(weight * nll.numel(), dtype=torch.float64,
                                                                  device=local.device)]))
        value = totals[0] / totals[1]
        return float(value), dd.world * local / totals[1].float()
    se = (step(xb)[:, w:] - yb[:, w:]) ** 2
    if a.loss == "output_rmse":
        local = weight * se.sum(dim=(0, 1))
        count = weight * se.shape[0] * se.shape[1]
        totals = dd.sum(torch.cat([local.double(), torch.tensor([count], dtype=torch.float64, device=local.device)]))
        per = torch.sqrt(totals[:-1] / totals[-1]).float()
        surrogate = dd.world * (local / (2.0 * per.clamp_min(1e-12) * totals[-1].float())).mean()
        return float(per.mean()), surrogate
    local = weight * se.sum()
    totals = dd.sum(torch.stack([local.double(), torch.tensor(weight * se.numel(), dtype=torch.float64,
                                                              device=local.device)]))
    value = torch.sqrt(totals[0] / totals[1]).float()
    return float(value), dd.world * local / (2.0 * value.clamp_min(1e-12) * totals[1].float())


def train(a) -> dict:
    dd = Distributed(a)
    try:
        return _train(a, dd)
    finally:
        dd.close()


def _train(a, dd) -> dict:
    torch.manual_seed(a.seed)
    np.random.seed(a.seed)
    torch.set_num_threads(a.threads)
    device = dd.device(a)
    if device.type == "cpu":
        torch.use_deterministic_algorithms(True)
    rate, norm, tx, ty, vx, vy, n_train, n_val, val_drives, ranges, val_files = build_dataset(a)
    if a.init:
        from export import model_from_spec
        model = model_from_spec(vf.read_weights(a.init), dropout=a.dropout, variance=a.variance)
    else:
        model = make_model(len(a.features), len(a.outputs), a.hidden, a.activation, a.slope, a.dropout, a.variance)
    # the mean trained on the mirror images too (a fixed mean keeps what the file it came from says)
    model.mirror_trained = a.augment_mirror > 0 or bool(a.init and a.freeze_mean and model.mirror_trained)
    with torch.no_grad():
        for k, v in list(norm.items()) + list(ranges.items()):
            getattr(model, k).copy_(torch.from_numpy(np.asarray(v, dtype=np.float32)))
    model.to(device)
    if a.freeze_mean:
        for name, prm in model.named_parameters():
            prm.requires_grad_(name.startswith("var_head."))
    trainable = [prm for prm in model.parameters() if prm.requires_grad]
    step = None
    if dd.on:
        from torch.nn.parallel import DistributedDataParallel
        step = DistributedDataParallel(_Forward(model, a.variance),
                                       device_ids=[device.index] if device.type == "cuda" else None)
    opt = torch.optim.Adam(trainable, lr=a.lr)
    steps_per_epoch = math.ceil(len(tx) / a.batch)
    total_steps = steps_per_epoch * a.epochs
    groups = freeze_groups(a.features)
    if a.augment_mirror > 0:
        mx = mirror_affine(a.features, norm["in_mean"], norm["in_std"])
        my = mirror_affine(a.outputs, norm["out_mean"], norm["out_std"])

    def lr_at(step: int) -> float:  # step counts from 0 over the whole run
        if a.lr_schedule == "constant":
            return a.lr
        return a.lr_min + 0.5 * (a.lr - a.lr_min) * (1 + math.cos(math.pi * min(step, total_steps) / total_steps))
    out = pathlib.Path(a.out)
    if dd.rank == 0:
        out.mkdir(parents=True, exist_ok=True)
    config = {k: v for k, v in vars(a).items() if k not in ("resume",)}
    config["mirror_trained"] = model.mirror_trained
    start, best, best_epoch, history = 1, float("inf"), 0, []
    gen = torch.Generator().manual_seed(a.seed)
    if a.resume:
        ck = torch.load(a.resume, map_location=device)
        model.load_state_dict(ck["model"])
        opt.load_state_dict(ck["optimizer"])
        gen.set_state(ck["generator"])
        start, best, best_epoch, history = ck["epoch"] + 1, ck["best"], ck["best_epoch"], ck["history"]
    if dd.rank == 0:
        print(f"train: {n_train} drives ({len(tx)} windows of {a.window}) + {n_val or 'time-split'} validation "
              f"({len(vx)} windows), {rate:g} Hz; {a.features} -> {a.outputs} ({a.target}); GRU {a.hidden} "
              f"{a.activation}; {device}" + (f"; {dd.world} processes ({dd.backend}), global batch {a.batch}"
                                             if dd.on else ""), flush=True)
    prog = Progress(a.quiet, silent=dd.rank != 0)
    started = time.monotonic()
    for epoch in range(start, a.epochs + 1):
        if a.max_minutes > 0 and history[start - 1:]:
            elapsed = time.monotonic() - started
            # every process stops when one would (their clocks differ by a little)
            if dd.sum(torch.tensor(float(elapsed + history[-1][3] > 60 * a.max_minutes))) > 0:
                if dd.rank == 0:
                    print(f"train: wall-time limit: --max-minutes {a.max_minutes:g} reached after epoch "
                          f"{epoch - 1} ({elapsed / 60:.2f} min; the next epoch would end past it); exporting the "
                          "best epoch", flush=True)
                break
        t0 = time.time()
        model.train()
        perm = torch.randperm(len(tx), generator=gen)
        nb = steps_per_epoch
        running = 0.0
        for i in range(nb):
            idx = perm[i * a.batch : (i + 1) * a.batch]
            xb, yb = tx[idx], ty[idx]  # copies (index tensor), so augmenting leaves tx alone
            if a.augment_mirror > 0:
                augment_mirror(xb, yb, a.augment_mirror, mx, my, gen)
            if a.augment_freeze > 0:
                augment_freeze(xb, a.augment_freeze, groups, gen)
            for g in opt.param_groups:
                g["lr"] = lr_at((epoch - 1) * nb + i)
            if dd.on:  # this process's part of the global batch (augmented as a whole, as one process does)
                part = dd.shard(torch.arange(len(xb)))
                n_valid = len(part)
                xs, ys = (xb[part], yb[part]) if n_valid else (xb[:1], yb[:1])
                value, surrogate = distributed_loss(a, step, xs.to(device), ys.to(device), n_valid, dd)
                opt.zero_grad(set_to_none=True)
                surrogate.backward()
                torch.nn.utils.clip_grad_norm_(trainable, a.clip)
                opt.step()
                running += value
                prog.batch(epoch, a.epochs, i + 1, nb, running / (i + 1))
                continue
            xb, yb = xb.to(device), yb.to(device)
            if a.variance:
                mean, log_var = model.forward_normalised_dist(xb)
                loss = gaussian_nll_after_warmup(mean, log_var, yb, a.warmup, a.beta)
            else:
                loss = rmse_after_warmup(model.forward_normalised(xb), yb, a.warmup, a.loss == "output_rmse")
            opt.zero_grad(set_to_none=True)
            loss.backward()
            torch.nn.utils.clip_grad_norm_(trainable, a.clip)
            opt.step()
            running += loss.item()
            prog.batch(epoch, a.epochs, i + 1, nb, running / (i + 1))
        train_loss = running / nb
        val_nll = []
        if a.val_mode == "drives" or a.variance:
            val_loss, val_per = evaluate_drives(model, val_drives, a.warmup, device, val_nll)
        else:
            val_loss, val_per = evaluate(model, vx, vy, a.warmup, 256, device)
        if a.loss == "output_rmse":  # early stopping on the quantity trained
            val_loss = float(val_per.mean())
        if a.variance:  # a proper scoring rule: the validation drives' Gaussian NLL
            val_loss = val_nll[0]
        seconds = time.time() - t0
        improved = val_loss < best
        if improved:
            best, best_epoch = val_loss, epoch
        history.append((epoch, train_loss, val_loss, seconds))
        if dd.rank == 0:
            ck = {"config": config, "model": model.state_dict(), "optimizer": opt.state_dict(),
                  "generator": gen.get_state(), "epoch": epoch, "best": best, "best_epoch": best_epoch,
                  "history": history, "sample_rate_hz": rate}
            torch.save(ck, out / "last.pt")
            if improved:
                torch.save(ck, out / "best.pt")
        phys = " ".join(f"{o} {r * s:.3g}" for o, r, s in zip(a.outputs, val_per, norm["out_std"]))
        prog.epoch(f"epoch {epoch:4d} train {train_loss:.4f} val {val_loss:.4f}{' *' if improved else '  '} "
                   f"(val RMSE {phys}) lr {opt.param_groups[0]['lr']:.3g} {seconds:.2f} s")
        if epoch - best_epoch >= a.patience:
            if dd.rank == 0:
                print(f"train: early stop: no better validation for {a.patience} epochs")
            break
    if dd.rank != 0:  # rank 0 writes the history and exports the best epoch
        dd.barrier()
        return {"history": history, "best": best, "best_epoch": best_epoch, "model": None, "rate": rate}
    with open(out / "history.csv", "w") as f:
        f.write("epoch,train_loss,val_loss,seconds\n")
        for h in history:
            f.write(",".join(str(v) for v in h) + "\n")
    best_ck = torch.load(out / "best.pt", map_location="cpu")
    best_model = model_from_checkpoint(best_ck)
    if a.variance:
        import calibrate
        files = val_files or expand(a.data)
        scales, report = calibrate.fit_model(best_model, a.features, files, a.outputs, a.warmup, a.calibrate_on)
        with torch.no_grad():
            best_model.var_scale.copy_(torch.from_numpy(scales.astype(np.float32)))
        print(report)
    export(best_model, a.features, a.outputs, rate, out / "model.vnn")
    print(f"train: best validation {best:.4f} at epoch {best_epoch}; {len(history)} epochs, "
          f"{sum(h[3] for h in history) / 60:.1f} min; exported {out / 'model.vnn'}")
    dd.barrier()
    return {"history": history, "best": best, "best_epoch": best_epoch, "model": best_model, "rate": rate}


def main(argv=None) -> int:
    train(parse_args(argv))
    return 0


if __name__ == "__main__":
    sys.exit(main())
