#!/usr/bin/python3
"""Exports a trained GruNet (or a checkpoint of train.py) to a velest weights file (*.vnn).

    /usr/bin/python3 tools/train/export.py CHECKPOINT.pt OUT.vnn
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

import velest_formats as vf


def spec_from_model(model, inputs, outputs, sample_rate_hz, version: int = vf.WEIGHTS_VERSION) -> vf.WeightsSpec:
    """The weights file of a GruNet: version 2 (default) carries the input ranges and, when the model
    has one, the variance head; version 1 (the old format, for golden files) neither."""
    np_ = lambda t: t.detach().cpu().float().numpy()  # noqa: E731
    spec = vf.WeightsSpec(
        inputs=list(inputs), outputs=list(outputs), hidden=list(model.hidden), activation=model.activation,
        leaky_slope=model.slope, sample_rate_hz=float(sample_rate_hz),
        input_mean=np_(model.in_mean), input_std=np_(model.in_std),
        output_mean=np_(model.out_mean), output_std=np_(model.out_std),
        layers=model.layer_weights(), dense_w=np_(model.dense.weight), dense_b=np_(model.dense.bias),
        version=version)
    if version >= 2:
        spec.input_min, spec.input_max = np_(model.in_min), np_(model.in_max)
        spec.mirror_trained = bool(model.mirror_trained)
        if model.has_variance:
            spec.var_w, spec.var_b = np_(model.var_head.weight), np_(model.var_head.bias)
            spec.var_scale = np_(model.var_scale)
    return spec


def model_from_spec(spec: vf.WeightsSpec, dropout: float = 0.0, variance: bool | None = None):
    """A GruNet holding a weights file's network (the inverse of spec_from_model). `variance`: give the
    model a variance head (True; a fresh, flat one if the file has none), drop the file's (False) or
    keep what the file has (None)."""
    import torch
    from model import GruNet
    want_var = spec.var_w is not None if variance is None else variance
    m = GruNet(len(spec.inputs), list(spec.hidden), len(spec.outputs), activation=spec.activation,
               slope=spec.leaky_slope, dropout=dropout, variance=want_var)
    t = lambda a: torch.from_numpy(np.asarray(a, dtype=np.float32).copy())  # noqa: E731
    with torch.no_grad():
        for layer, (w_ih, w_hh, b_ih, b_hh) in zip(m.layers, spec.layers):
            for name, a in (("weight_ih_l0", w_ih), ("weight_hh_l0", w_hh), ("bias_ih_l0", b_ih),
                            ("bias_hh_l0", b_hh)):
                getattr(layer, name).copy_(t(a))
        m.dense.weight.copy_(t(spec.dense_w))
        m.dense.bias.copy_(t(spec.dense_b))
        for name, a in (("in_mean", spec.input_mean), ("in_std", spec.input_std), ("out_mean", spec.output_mean),
                        ("out_std", spec.output_std), ("in_min", spec.input_min), ("in_max", spec.input_max)):
            if a is not None:
                getattr(m, name).copy_(t(a))
        if want_var and spec.var_w is not None:
            m.var_head.weight.copy_(t(spec.var_w))
            m.var_head.bias.copy_(t(spec.var_b))
            m.var_scale.copy_(t(spec.var_scale))
    m.mirror_trained = spec.mirror_trained
    m.eval()
    return m


def export(model, inputs, outputs, sample_rate_hz, path) -> None:
    vf.write_weights(path, spec_from_model(model, inputs, outputs, sample_rate_hz))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("checkpoint")
    ap.add_argument("out")
    a = ap.parse_args(argv)
    import torch
    from model import model_from_checkpoint
    ck = torch.load(a.checkpoint, map_location="cpu")
    model = model_from_checkpoint(ck)
    export(model, ck["config"]["features"], ck["config"]["outputs"], ck["sample_rate_hz"], a.out)
    print(f"export: {a.out}: {model.hidden} {model.activation}, inputs {ck['config']['features']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
