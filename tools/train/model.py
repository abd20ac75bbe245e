"""The GRU network in PyTorch, shaped exactly as the C++ inference runs it
(nn/include/velest/nn/gru.hpp): GRU layers, output dropout (training only), a
dense head; input/output normalisation kept as buffers.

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


class GruNet(nn.Module):
    def __init__(self, n_in: int, hidden: list[int], n_out: int, activation: str = "tanh", slope: float = 0.2,
                 dropout: float = 0.075):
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
        self.register_buffer("in_mean", torch.zeros(n_in))
        self.register_buffer("in_std", torch.ones(n_in))
        self.register_buffer("out_mean", torch.zeros(n_out))
        self.register_buffer("out_std", torch.ones(n_out))

    def forward_normalised(self, xn: torch.Tensor) -> torch.Tensor:
        """[B, T, n_in] normalised inputs -> [B, T, n_out] normalised outputs (hidden state starts at 0)."""
        h = xn
        for layer in self.layers:
            h, _ = layer(h)
        return self.dense(self.dropout(h))

    def forward(self, x_raw: torch.Tensor) -> torch.Tensor:
        """Raw inputs -> outputs in physical units, as the C++ network computes them."""
        yn = self.forward_normalised((x_raw - self.in_mean) / self.in_std)
        return yn * self.out_std + self.out_mean

    def layer_weights(self):
        """[(W_ih, W_hh, b_ih, b_hh)] per layer, PyTorch's r, z, n order, as numpy float32."""
        out = []
        for layer in self.layers:
            out.append(tuple(getattr(layer, n).detach().cpu().float().numpy()
                             for n in ("weight_ih_l0", "weight_hh_l0", "bias_ih_l0", "bias_hh_l0")))
        return out
