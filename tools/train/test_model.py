#!/usr/bin/python3
"""Checks model.LeakyGru's fast recurrence (hand-written backward) against the
same equations through autograd (LeakyGru.forward_reference) and, with tanh,
against PyTorch's nn.GRU: outputs and every gradient, in float64 (to rounding)
and float32. Run by ctest (test_nn_train_model) and by make_golden.py.

    /usr/bin/python3 tools/train/test_model.py
"""

from __future__ import annotations

import sys

import torch

from model import LeakyGru


def max_rel(a: torch.Tensor, b: torch.Tensor) -> float:
    return ((a - b).abs().max() / b.abs().max().clamp_min(1e-30)).item()


def compare(activation: str, dtype: torch.dtype, with_h0: bool) -> float:
    """Largest relative difference of the output, the final state and all gradients."""
    torch.manual_seed(3)
    cell = LeakyGru(7, 16, activation=activation).to(dtype)
    with torch.no_grad():
        for p in cell.parameters():
            p.mul_(2.0)  # gates out of their linear range
    x = torch.randn(4, 60, 7, dtype=dtype, requires_grad=True)
    h0 = torch.randn(1, 4, 16, dtype=dtype, requires_grad=True) if with_h0 else None
    w = torch.randn(4, 60, 16, dtype=dtype)  # a loss that weighs every output differently
    results = []
    for fn in (cell.forward, cell.forward_reference):
        for p in list(cell.parameters()) + [x] + ([h0] if with_h0 else []):
            p.grad = None
        y, h_last = fn(x, h0)
        ((y * w).sum() + (h_last ** 2).sum()).backward()
        grads = [p.grad.clone() for p in cell.parameters()] + [x.grad.clone()] + ([h0.grad.clone()] if with_h0 else [])
        results.append([y.detach(), h_last.detach()] + grads)
    return max(max_rel(a, b) for a, b in zip(*results))


def nn_gru_difference() -> float:
    torch.manual_seed(1)
    ref = torch.nn.GRU(7, 16, batch_first=True)
    mine = LeakyGru(7, 16, activation="tanh")
    with torch.no_grad():
        for n in ("weight_ih_l0", "weight_hh_l0", "bias_ih_l0", "bias_hh_l0"):
            getattr(mine, n).copy_(getattr(ref, n))
    x = torch.randn(3, 50, 7)
    return (ref(x)[0] - mine(x)[0]).abs().max().item()


def main() -> int:
    torch.set_num_threads(1)
    failures = 0
    for activation in ("leaky_relu", "tanh"):
        for dtype, tol in ((torch.float64, 1e-12), (torch.float32, 1e-5)):
            for with_h0 in (False, True):
                err = compare(activation, dtype, with_h0)
                ok = err <= tol
                failures += not ok
                print(f"{'ok  ' if ok else 'FAIL'} fast vs autograd recurrence, {activation}, {dtype}, "
                      f"h0 {'given' if with_h0 else 'zero'}: max relative difference {err:.3g} (<= {tol:g})")
    err = nn_gru_difference()
    failures += err > 1e-6
    print(f"{'ok  ' if err <= 1e-6 else 'FAIL'} LeakyGru(tanh) vs nn.GRU: max difference {err:.3g} (<= 1e-6)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
