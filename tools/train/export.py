#!/usr/bin/python3
"""Exports a trained GruNet (or a checkpoint of train.py) to a velest weights file (*.vnn).

    /usr/bin/python3 tools/train/export.py CHECKPOINT.pt OUT.vnn
"""

from __future__ import annotations

import argparse
import sys

import velest_formats as vf


def spec_from_model(model, inputs, outputs, sample_rate_hz) -> vf.WeightsSpec:
    return vf.WeightsSpec(
        inputs=list(inputs), outputs=list(outputs), hidden=list(model.hidden), activation=model.activation,
        leaky_slope=model.slope, sample_rate_hz=float(sample_rate_hz),
        input_mean=model.in_mean.cpu().numpy(), input_std=model.in_std.cpu().numpy(),
        output_mean=model.out_mean.cpu().numpy(), output_std=model.out_std.cpu().numpy(),
        layers=model.layer_weights(),
        dense_w=model.dense.weight.detach().cpu().numpy(), dense_b=model.dense.bias.detach().cpu().numpy())


def export(model, inputs, outputs, sample_rate_hz, path) -> None:
    vf.write_weights(path, spec_from_model(model, inputs, outputs, sample_rate_hz))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("checkpoint")
    ap.add_argument("out")
    a = ap.parse_args(argv)
    import torch
    from train import model_from_checkpoint
    ck = torch.load(a.checkpoint, map_location="cpu")
    model = model_from_checkpoint(ck)
    export(model, ck["config"]["features"], ck["config"]["outputs"], ck["sample_rate_hz"], a.out)
    print(f"export: {a.out}: {model.hidden} {model.activation}, inputs {ck['config']['features']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
