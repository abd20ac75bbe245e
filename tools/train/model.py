"""The GRU network in PyTorch, shaped exactly as the C++ inference runs it
(nn/include/velest/nn/gru.hpp): GRU layers, output dropout (training only), a
dense head; input/output normalisation kept as buffers. With `variance=True` a
second dense head beside the first gives each output's log-variance (of the
normalised output), the Gaussian head of nn/include/velest/nn/weights.hpp's
version 2; its calibration (`var_scale`) and the training inputs' ranges
(`in_min`, `in_max`) are buffers too.

The candidate activation is tanh (PyTorch's nn.GRU, the reference for the gate
order) or leaky-ReLU (the paper's choice; nn.GRU has only tanh, so
LeakyGru implements the same equations with the activation swapped and the
input projection of a whole window done in one matrix product).
"""

from __future__ import annotations

import math

import torch
from torch import nn


class LeakyGru(nn.Module):
    """One GRU layer with PyTorch's equations and parameter names, candidate g = leaky-ReLU (or tanh)."""

    def __init__(self, input_size: int, hidden_size: int, activation: str = "leaky_relu", slope: float = 0.2):
        super().__init__()
        self.input_size, self.hidden_size = input_size, hidden_size
        self.activation, self.slope = activation, float(slope)
        self.weight_ih_l0 = nn.Parameter(torch.empty(3 * hidden_size, input_size))
        self.weight_hh_l0 = nn.Parameter(torch.empty(3 * hidden_size, hidden_size))
        self.bias_ih_l0 = nn.Parameter(torch.empty(3 * hidden_size))
        self.bias_hh_l0 = nn.Parameter(torch.empty(3 * hidden_size))
        k = 1.0 / math.sqrt(hidden_size)
        for p in self.parameters():
            nn.init.uniform_(p, -k, k)

    def forward(self, x: torch.Tensor, h0: torch.Tensor | None = None):
        """[B, T, I] -> ([B, T, H], [1, B, H]); hidden state from h0 (or 0).

        The input projections of all steps are one matrix product (autograd);
        the recurrence is _GruRecurrence, whose hand-written backward pass
        makes a training step about 2x faster than autograd through the loop
        (forward_reference). The two agree to rounding (tools/train/test_model.py).
        """
        gi = torch.nn.functional.linear(x, self.weight_ih_l0, self.bias_ih_l0)
        h = x.new_zeros(x.shape[0], self.hidden_size) if h0 is None else h0[0]
        y = _GruRecurrence.apply(gi, h, self.weight_hh_l0, self.bias_hh_l0, self.activation == "tanh", self.slope)
        return y, y[:, -1].unsqueeze(0)

    def forward_reference(self, x: torch.Tensor, h0: torch.Tensor | None = None):
        """The same equations through autograd, one step at a time (the reference of the fast path)."""
        b, t, _ = x.shape
        hs = self.hidden_size
        h = x.new_zeros(b, hs) if h0 is None else h0[0]
        # Input projections of all steps in one product; unbind (not gi[:, k]) so
        # that backward assembles their gradient once, not a full-size zero
        # tensor per step.
        gis = torch.nn.functional.linear(x, self.weight_ih_l0, self.bias_ih_l0).unbind(1)  # T x [B, 3H]
        w_hh_t = self.weight_hh_l0.t()
        outs = []
        for k in range(t):
            gh = torch.addmm(self.bias_hh_l0, h, w_hh_t)
            g = gis[k]
            rz = torch.sigmoid(g[:, : 2 * hs] + gh[:, : 2 * hs])
            r, z = rz[:, :hs], rz[:, hs:]
            pre = g[:, 2 * hs :] + r * gh[:, 2 * hs :]
            n = torch.tanh(pre) if self.activation == "tanh" else torch.nn.functional.leaky_relu(pre, self.slope)
            h = (1 - z) * n + z * h
            outs.append(h)
        y = torch.stack(outs, dim=1)
        return y, h.unsqueeze(0)


class _GruRecurrence(torch.autograd.Function):
    """h_t = (1 - z) * n + z * h_{t-1} over a window, from the input projections gi.

    gi: [B, T, 3H] (W_ih x + b_ih, r z n order), h0: [B, H], w_hh: [3H, H],
    b_hh: [3H] -> [B, T, H]. Candidate n = tanh or leaky-ReLU(slope) of
    gi_n + r * (W_hn h + b_hn), as PyTorch's nn.GRU. Backward: plain
    back-propagation through time with the per-step factors precomputed over
    the whole window, so each step is a handful of tensor operations.
    """

    @staticmethod
    def forward(ctx, gi, h0, w_hh, b_hh, tanh: bool, slope: float):
        b, t, h3 = gi.shape
        hs = h3 // 3
        rz_all = gi.new_empty(t, b, 2 * hs)
        hn_all = gi.new_empty(t, b, hs)
        n_all = gi.new_empty(t, b, hs)
        h_all = gi.new_empty(t + 1, b, hs)  # h_all[k] = hidden state before step k
        h_all[0] = h0
        w_hh_t = w_hh.t()
        h = h_all[0]
        for k in range(t):
            gh = torch.addmm(b_hh, h, w_hh_t)
            g = gi[:, k]
            rz = torch.sigmoid(g[:, : 2 * hs] + gh[:, : 2 * hs], out=rz_all[k])
            r, z = rz[:, :hs], rz[:, hs:]
            hn = hn_all[k]
            hn.copy_(gh[:, 2 * hs :])
            pre = g[:, 2 * hs :] + r * hn
            n = torch.tanh(pre, out=n_all[k]) if tanh else \
                torch._C._nn.leaky_relu(pre, slope, out=n_all[k])
            h = torch.add((1 - z) * n, z * h, out=h_all[k + 1])
        ctx.tanh, ctx.slope = tanh, slope
        ctx.save_for_backward(w_hh, rz_all, hn_all, n_all, h_all)
        return h_all[1:].transpose(0, 1)

    @staticmethod
    def backward(ctx, dy):
        w_hh, rz_all, hn_all, n_all, h_all = ctx.saved_tensors
        t, b, hs = n_all.shape
        r_all, z_all = rz_all[..., :hs], rz_all[..., hs:]
        # d n / d pre from n (leaky-ReLU keeps the sign of pre for slope > 0)
        if ctx.tanh:
            dact = 1 - n_all * n_all
        else:
            dact = torch.where(n_all > 0, n_all.new_ones(()), n_all.new_full((), ctx.slope))
        a_pre = (1 - z_all) * dact                               # dL/dpre = dh * a_pre
        a_z = (h_all[:-1] - n_all) * z_all * (1 - z_all)         # dL/d(z pre-activation) = dh * a_z
        a_r = hn_all * r_all * (1 - r_all)                       # dL/d(r pre-activation) = dpre * a_r
        dy_t = dy.transpose(0, 1)
        dgh_all = dy.new_empty(t, b, 3 * hs)                     # dL/d(W_hh h + b_hh)
        dpre_all = dy.new_empty(t, b, hs)
        dh = dy.new_zeros(b, hs)
        for k in range(t - 1, -1, -1):
            dh = dh + dy_t[k]
            dgh = dgh_all[k]
            dpre = torch.mul(dh, a_pre[k], out=dpre_all[k])
            torch.mul(dpre, a_r[k], out=dgh[:, :hs])
            torch.mul(dh, a_z[k], out=dgh[:, hs : 2 * hs])
            torch.mul(dpre, r_all[k], out=dgh[:, 2 * hs :])
            dh = torch.addmm(dh * z_all[k], dgh, w_hh)
        flat = dgh_all.reshape(t * b, 3 * hs)
        dw_hh = flat.t().mm(h_all[:-1].reshape(t * b, hs))
        db_hh = flat.sum(0)
        dgi = torch.cat([dgh_all[..., : 2 * hs], dpre_all], dim=2).transpose(0, 1)
        return dgi, dh, dw_hh, db_hh, None, None


class GruNet(nn.Module):
    def __init__(self, n_in: int, hidden: list[int], n_out: int, activation: str = "tanh", slope: float = 0.2,
                 dropout: float = 0.075, variance: bool = False):
        super().__init__()
        if activation not in ("tanh", "leaky_relu"):
            raise ValueError(f"activation {activation}: tanh or leaky_relu")
        self.hidden, self.activation, self.slope = list(hidden), activation, float(slope)
        layers = []
        fan_in = n_in
        for h in hidden:
            layers.append(nn.GRU(fan_in, h, batch_first=True) if activation == "tanh"
                          else LeakyGru(fan_in, h, activation, slope))
            fan_in = h
        self.layers = nn.ModuleList(layers)
        self.dropout = nn.Dropout(dropout)
        self.dense = nn.Linear(fan_in, n_out)
        self.var_head = nn.Linear(fan_in, n_out) if variance else None
        if variance:  # start at the variance of the normalised outputs (1) and flat
            nn.init.zeros_(self.var_head.weight)
            nn.init.zeros_(self.var_head.bias)
        # trained on the drives' mirror images too (train.py --augment-mirror): the weights file says so
        self.mirror_trained = False
        self.register_buffer("var_scale", torch.ones(n_out))
        self.register_buffer("in_min", torch.full((n_in,), -float(torch.finfo(torch.float32).max)))
        self.register_buffer("in_max", torch.full((n_in,), float(torch.finfo(torch.float32).max)))
        self.register_buffer("in_mean", torch.zeros(n_in))
        self.register_buffer("in_std", torch.ones(n_in))
        self.register_buffer("out_mean", torch.zeros(n_out))
        self.register_buffer("out_std", torch.ones(n_out))

    @property
    def has_variance(self) -> bool:
        return self.var_head is not None

    def forward_normalised(self, xn: torch.Tensor) -> torch.Tensor:
        """[B, T, n_in] normalised inputs -> [B, T, n_out] normalised outputs (hidden state starts at 0)."""
        return self.forward_normalised_dist(xn)[0]

    def forward_normalised_dist(self, xn: torch.Tensor):
        """-> (mean, log-variance) of the normalised outputs, [B, T, n_out] each; the log-variance is
        None without a variance head. Both heads read the same (dropped-out) last hidden state;
        var_scale (the calibration) is not applied here."""
        return self.forward_normalised_dist_state(xn)[:2]

    def forward_normalised_dist_state(self, xn: torch.Tensor):
        """forward_normalised_dist's (mean, log-variance) and the last GRU layer's state [B, T, hidden] that
        both heads read (before dropout)."""
        state = xn
        for layer in self.layers:
            state, _ = layer(state)
        h = self.dropout(state)
        return self.dense(h), (self.var_head(h) if self.var_head is not None else None), state

    def forward(self, x_raw: torch.Tensor) -> torch.Tensor:
        """Raw inputs -> outputs in physical units, as the C++ network computes them."""
        yn = self.forward_normalised((x_raw - self.in_mean) / self.in_std)
        return yn * self.out_std + self.out_mean

    def forward_dist(self, x_raw: torch.Tensor):
        """Raw inputs -> (mean, variance) in physical units, calibrated, as the C++ network computes them
        (the log-variance clamped to [-30, 30] as there); variance None without a variance head."""
        return self.forward_dist_state(x_raw)[:2]

    def forward_dist_state(self, x_raw: torch.Tensor):
        """forward_dist's (mean, variance) and the last GRU layer's state [B, T, hidden] the heads read."""
        yn, s, state = self.forward_normalised_dist_state((x_raw - self.in_mean) / self.in_std)
        mean = yn * self.out_std + self.out_mean
        if s is None:
            return mean, None, state
        return mean, torch.exp(s.clamp(-30.0, 30.0)) * self.out_std**2 * self.var_scale, state

    def layer_weights(self):
        """[(W_ih, W_hh, b_ih, b_hh)] per layer, PyTorch's r, z, n order, as numpy float32."""
        out = []
        for layer in self.layers:
            out.append(tuple(getattr(layer, n).detach().cpu().float().numpy()
                             for n in ("weight_ih_l0", "weight_hh_l0", "bias_ih_l0", "bias_hh_l0")))
        return out


def make_model(n_in, n_out, hidden, activation, slope, dropout, variance=False) -> GruNet:
    return GruNet(n_in, hidden, n_out, activation=activation, slope=slope, dropout=dropout, variance=variance)


def model_from_checkpoint(ck) -> GruNet:
    """The network of a training checkpoint (train.py's best epoch), in eval mode."""
    c = ck["config"]
    m = make_model(len(c["features"]), len(c["outputs"]), c["hidden"], c["activation"], c["slope"], c["dropout"],
                   c.get("variance", False))
    m.load_state_dict(ck["model"])
    m.mirror_trained = bool(c.get("mirror_trained", False))
    m.eval()
    return m
