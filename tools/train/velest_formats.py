"""velest's file formats on the Python side, and the signal names.

- Signal and output names: parsed out of nn/include/velest/nn/features.hpp (the
  one source of truth), never listed here. `velest-nn names` prints the C++
  view; test_nn_train_smoke compares the two.
- Feature files (*.vfeat): read and written exactly as nn/include/velest/nn/feature_file.hpp
  describes (the C++ writer is the one the feature tool uses).
- Weights files (*.vnn): written and read as nn/include/velest/nn/weights.hpp describes
  (version 2: the variance head, its calibration and the training inputs' ranges;
  version 1 files, which have none of these, still read).

numpy only (no torch), so that tools which only read data do not need torch.
"""

from __future__ import annotations

import dataclasses
import pathlib
import re
import struct
import zlib

import numpy as np

REPO = pathlib.Path(__file__).resolve().parents[2]
FEATURES_HPP = REPO / "nn" / "include" / "velest" / "nn" / "features.hpp"

FEATURE_MAGIC = b"VELESTFT"
FEATURE_VERSION = 1
WEIGHTS_MAGIC = b"VELESTNN"
WEIGHTS_VERSION = 2
WEIGHTS_VERSIONS = (1, 2)  # the versions read; encode_weights writes either
WEIGHTS_FLAG_VARIANCE = 1  # version 2 flags: bit 0, the file has a variance head
WEIGHTS_FLAG_MIRROR = 2  # bit 1: trained on the drives' mirror images too (train.py --augment-mirror)
ACTIVATIONS = {"tanh": 0, "leaky_relu": 1}
TARGET_PREFIX = "target."
TRUTH_PREFIX = "truth."


def _block(text: str, name: str) -> str:
    m = re.search(r"// BEGIN velest " + name + r"[^\n]*\n(.*?)// END velest " + name, text, re.S)
    if not m:
        raise RuntimeError(f"{FEATURES_HPP}: no 'BEGIN velest {name}' block")
    return m.group(1)


def _parse_header(path: pathlib.Path = FEATURES_HPP):
    text = path.read_text()
    signals = re.findall(r'\{Signal::(\w+),\s*"(\w+)",\s*"([^"]*)"\}', _block(text, "signal table"))
    outputs = re.findall(r'\{Output::(\w+),\s*"(\w+)",\s*"([^"]*)"\}', _block(text, "output table"))
    paper = re.findall(r"Signal::(\w+)", _block(text, "paper features"))
    mirror = _block(text, "mirror image")
    negated = re.findall(r"(?:Signal|Output)::(\w+)", mirror.split("kMirrorSwappedSignals")[0])
    swapped = re.findall(r"\{Signal::(\w+),\s*Signal::(\w+)\}", mirror)
    for enum, name, _ in signals + outputs:
        if enum != name:
            raise RuntimeError(f"{path}: enumerator {enum} has name {name}; velest keeps them equal")
    if not signals or not outputs or not paper:
        raise RuntimeError(f"{path}: could not parse the signal tables")
    if not negated or not swapped:
        raise RuntimeError(f"{path}: could not parse the mirror image table")
    return ([(n, u) for _, n, u in signals], [(n, u) for _, n, u in outputs], paper, negated, swapped)


_SIGNALS, _OUTPUTS, _PAPER, _MIRROR_NEGATED, _MIRROR_SWAPPED = _parse_header()
SIGNALS: list[str] = [n for n, _ in _SIGNALS]
SIGNAL_UNITS: dict[str, str] = dict(_SIGNALS)
OUTPUTS: list[str] = [n for n, _ in _OUTPUTS]
OUTPUT_UNITS: dict[str, str] = dict(_OUTPUTS)
PAPER_FEATURES: list[str] = list(_PAPER)
# The left-right mirror image (features.hpp's kMirror* tables): the signals and outputs that change sign,
# and the pairs that swap.
MIRROR_NEGATED: frozenset[str] = frozenset(_MIRROR_NEGATED)
MIRROR_SWAPPED: list[tuple[str, str]] = [(a, b) for a, b in _MIRROR_SWAPPED]

FEATURE_SETS = {"paper": PAPER_FEATURES, "all": SIGNALS}


def mirror_map(names):
    """(perm, sign): column j of the mirror image is sign[j] * column perm[j] (MIRROR_NEGATED, MIRROR_SWAPPED).
    A name whose partner is not among `names` cannot be mirrored (e.g. torque_fl without torque_fr): an error."""
    partner = {}
    for l, r in MIRROR_SWAPPED:
        partner[l], partner[r] = r, l
    perm, sign = [], []
    for n in names:
        m = partner.get(n, n)
        if m not in names:
            raise SystemExit(f"mirror image: {n} has no mirror partner {m} among {list(names)}")
        perm.append(list(names).index(m))
        sign.append(-1.0 if n in MIRROR_NEGATED else 1.0)
    return np.asarray(perm), np.asarray(sign, dtype=np.float32)


def resolve_features(spec: str) -> list[str]:
    """'paper', 'all' or a comma-separated list of signal names."""
    if spec in FEATURE_SETS:
        return list(FEATURE_SETS[spec])
    names = [s.strip() for s in spec.split(",") if s.strip()]
    bad = [n for n in names if n not in SIGNALS]
    if bad or not names:
        raise ValueError(f"unknown signal(s) {bad}; velest knows {SIGNALS} (nn/include/velest/nn/features.hpp)")
    return names


def resolve_outputs(spec: str) -> list[str]:
    if spec == "all":
        return list(OUTPUTS)
    names = [s.strip() for s in spec.split(",") if s.strip()]
    bad = [n for n in names if n not in OUTPUTS]
    if bad or not names:
        raise ValueError(f"unknown output(s) {bad}; velest estimates {OUTPUTS}")
    return names


# ---------------------------------------------------------------- feature files
@dataclasses.dataclass
class FeatureTable:
    sample_rate_hz: float
    t0_s: float
    columns: list[str]
    units: list[str]
    meta: str
    data: np.ndarray  # float32 [rows, columns]

    def column(self, name: str) -> np.ndarray:
        try:
            return self.data[:, self.columns.index(name)]
        except ValueError:
            raise KeyError(f"no column '{name}' (has {self.columns})") from None

    def has(self, name: str) -> bool:
        return name in self.columns

    def meta_fields(self) -> dict[str, str]:
        """The meta text's `key=value` lines."""
        return dict(line.split("=", 1) for line in self.meta.splitlines() if "=" in line)

    def reserved(self) -> bool:
        """One of velest's held-out or benchmark drives: velest-sim marks a drive whose seeds are
        reserved (reserved_seeds.hpp) `reserved: true` in its truth file, and velest-features copies
        that into the meta. No training, tuning or model selection may use such a drive."""
        return self.meta_fields().get("reserved", "").strip() == "true"


def refuse_reserved(path, table: FeatureTable, tool: str) -> None:
    """Exits with one line naming the file if it is a reserved (held-out or benchmark) drive."""
    if table.reserved():
        drive = table.meta_fields().get("drive", "?")
        raise SystemExit(f"{tool}: {path}: drive {drive} is one of velest's reserved held-out or benchmark drives "
                         f"(meta reserved=true; seeds in `velest-sim reserved`): no training, tuning or model "
                         f"selection may use it")


class FormatError(Exception):
    pass


def write_feature_file(path, table: FeatureTable) -> None:
    data = np.ascontiguousarray(table.data, dtype="<f4")
    if data.ndim != 2 or data.shape[1] != len(table.columns) or len(table.units) != len(table.columns):
        raise ValueError("feature table: data shape does not match the columns")
    out = bytearray(FEATURE_MAGIC)
    out += struct.pack("<IddQ", FEATURE_VERSION, table.sample_rate_hz, table.t0_s, data.shape[0])
    out += struct.pack("<I", len(table.columns))
    for name, unit in zip(table.columns, table.units):
        if not re.fullmatch(r"[a-z0-9_.]+", name):
            raise ValueError(f"column name '{name}' is not [a-z0-9_.]+")
        for s in (name.encode(), unit.encode()):
            out += struct.pack("<B", len(s)) + s
    meta = table.meta.encode()
    out += struct.pack("<H", len(meta)) + meta
    out += data.tobytes()
    out += struct.pack("<I", zlib.crc32(out))
    pathlib.Path(path).write_bytes(bytes(out))


def read_feature_file(path) -> FeatureTable:
    b = pathlib.Path(path).read_bytes()
    where = str(path)

    def need(pos, n, what):
        if len(b) - pos < n:
            raise FormatError(f"{where}: truncated: ends at byte {len(b)} inside {what}")

    need(0, 8 + 4 + 8 + 8 + 8 + 4, "header")
    if b[:8] != FEATURE_MAGIC:
        raise FormatError(f"{where}: not a velest feature file (no VELESTFT magic)")
    version, rate, t0, rows, ncols = struct.unpack_from("<IddQI", b, 8)
    if version != FEATURE_VERSION:
        raise FormatError(f"{where}: feature file version {version}, this reader reads {FEATURE_VERSION}")
    pos = 8 + 4 + 8 + 8 + 8 + 4
    cols, units = [], []
    for _ in range(ncols):
        for lst in (cols, units):
            need(pos, 1, "column names")
            n = b[pos]
            need(pos + 1, n, "column names")
            lst.append(b[pos + 1 : pos + 1 + n].decode())
            pos += 1 + n
    need(pos, 2, "meta")
    (mlen,) = struct.unpack_from("<H", b, pos)
    need(pos + 2, mlen, "meta")
    meta = b[pos + 2 : pos + 2 + mlen].decode()
    pos += 2 + mlen
    nbytes = rows * ncols * 4
    need(pos, nbytes + 4, f"data ({rows} rows x {ncols} columns)")
    data = np.frombuffer(b, dtype="<f4", count=rows * ncols, offset=pos).reshape(rows, ncols).astype(np.float32)
    pos += nbytes
    (crc,) = struct.unpack_from("<I", b, pos)
    if crc != zlib.crc32(b[:pos]):
        raise FormatError(f"{where}: bad checksum")
    if pos + 4 != len(b):
        raise FormatError(f"{where}: {len(b) - pos - 4} bytes after the checksum")
    return FeatureTable(rate, t0, cols, units, meta, data)


def standard_columns(inputs, targets=(), truth=()):
    cols = list(inputs) + [TARGET_PREFIX + o for o in targets] + [TRUTH_PREFIX + o for o in truth]
    units = [SIGNAL_UNITS[s] for s in inputs] + [OUTPUT_UNITS[o] for o in list(targets) + list(truth)]
    return cols, units


# ---------------------------------------------------------------- weights files
@dataclasses.dataclass
class WeightsSpec:
    inputs: list[str]
    outputs: list[str]
    hidden: list[int]
    activation: str
    leaky_slope: float
    sample_rate_hz: float
    input_mean: np.ndarray
    input_std: np.ndarray
    output_mean: np.ndarray
    output_std: np.ndarray
    layers: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]  # (W_ih, W_hh, b_ih, b_hh), r,z,n
    dense_w: np.ndarray
    dense_b: np.ndarray
    # version 2: the range [min, max] of each input in the training data (raw units; None: unknown,
    # written as -FLT_MAX / +FLT_MAX) and the variance head (None: the network has none). The head
    # gives s = var_w h + var_b, the log-variance of the normalised output; the variance in the
    # output's units is exp(s) * output_std^2 * var_scale (var_scale: the calibration, 1 = none).
    input_min: np.ndarray | None = None
    input_max: np.ndarray | None = None
    var_w: np.ndarray | None = None
    var_b: np.ndarray | None = None
    var_scale: np.ndarray | None = None
    # version 2: trained on the left-right mirror images too (train.py --augment-mirror), so that the
    # network on a mirrored drive is as good as on the drive itself: the app averages the two
    mirror_trained: bool = False
    version: int = WEIGHTS_VERSION


FLT_MAX = float(np.finfo(np.float32).max)


def encode_weights(s: WeightsSpec) -> bytes:
    for n in s.inputs:
        if n not in SIGNALS:
            raise ValueError(f"input '{n}' is not a velest signal")
    for n in s.outputs:
        if n not in OUTPUTS:
            raise ValueError(f"output '{n}' is not a velest output")
    if s.version not in WEIGHTS_VERSIONS:
        raise ValueError(f"weights version {s.version}: velest writes {WEIGHTS_VERSIONS}")
    has_var = s.var_w is not None
    if s.version == 1 and (has_var or s.input_min is not None or s.mirror_trained):
        raise ValueError("a version 1 weights file has no variance head, no input ranges and no flags")
    out = bytearray(WEIGHTS_MAGIC)
    out += struct.pack("<IIII", s.version, len(s.inputs), len(s.outputs), len(s.hidden))
    out += struct.pack(f"<{len(s.hidden)}I", *s.hidden)
    out += struct.pack("<Iff", ACTIVATIONS[s.activation], s.leaky_slope, s.sample_rate_hz)
    for n in list(s.inputs) + list(s.outputs):
        out += struct.pack("<B", len(n)) + n.encode()

    def f32(a, shape):
        a = np.asarray(a, dtype="<f4")
        if a.shape != shape:
            raise ValueError(f"weights: shape {a.shape}, expected {shape}")
        return a.tobytes()

    ni, no = len(s.inputs), len(s.outputs)
    out += f32(s.input_mean, (ni,)) + f32(s.input_std, (ni,)) + f32(s.output_mean, (no,)) + f32(s.output_std, (no,))
    fan_in = ni
    for h, (w_ih, w_hh, b_ih, b_hh) in zip(s.hidden, s.layers):
        out += f32(w_ih, (3 * h, fan_in)) + f32(w_hh, (3 * h, h)) + f32(b_ih, (3 * h,)) + f32(b_hh, (3 * h,))
        fan_in = h
    out += f32(s.dense_w, (no, fan_in)) + f32(s.dense_b, (no,))
    if s.version >= 2:
        out += struct.pack("<I", (WEIGHTS_FLAG_VARIANCE if has_var else 0) |
                           (WEIGHTS_FLAG_MIRROR if s.mirror_trained else 0))
        lo = np.full(ni, -FLT_MAX) if s.input_min is None else np.asarray(s.input_min, np.float64)
        hi = np.full(ni, FLT_MAX) if s.input_max is None else np.asarray(s.input_max, np.float64)
        if not (np.isfinite(lo).all() and np.isfinite(hi).all() and (lo <= hi).all()):
            raise ValueError("input ranges: min <= max and finite, please")
        out += f32(lo, (ni,)) + f32(hi, (ni,))
        if has_var:
            scale = np.ones(no) if s.var_scale is None else np.asarray(s.var_scale)
            if not (np.isfinite(scale).all() and (scale > 0).all()):
                raise ValueError(f"variance scale {scale}: positive and finite, please")
            out += f32(s.var_w, (no, fan_in)) + f32(s.var_b, (no,)) + f32(scale, (no,))
    out += struct.pack("<I", zlib.crc32(out))
    return bytes(out)


def write_weights(path, s: WeightsSpec) -> None:
    pathlib.Path(path).write_bytes(encode_weights(s))


def decode_weights(b: bytes, where: str = "weights") -> WeightsSpec:
    """The inverse of encode_weights (versions 1 and 2); FormatError with the reason otherwise."""
    pos = 0

    def take(n, what):
        nonlocal pos
        if len(b) - pos < n:
            raise FormatError(f"{where}: truncated: ends at byte {len(b)} inside {what}")
        chunk = b[pos : pos + n]
        pos += n
        return chunk

    def u32(what):
        return struct.unpack("<I", take(4, what))[0]

    def floats(shape, what):
        n = int(np.prod(shape))
        a = np.frombuffer(take(4 * n, what), dtype="<f4").astype(np.float32).reshape(shape)
        if not np.isfinite(a).all():
            raise FormatError(f"{where}: {what} has a value that is not finite")
        return a

    if take(8, "magic") != WEIGHTS_MAGIC:
        raise FormatError(f"{where}: not a velest weights file (no VELESTNN magic)")
    version = u32("version")
    if version not in WEIGHTS_VERSIONS:
        raise FormatError(f"{where}: weights file version {version}, this reader reads {WEIGHTS_VERSIONS}")
    ni, no, nl = u32("n_inputs"), u32("n_outputs"), u32("n_layers")
    hidden = [u32("hidden sizes") for _ in range(nl)]
    act = u32("activation")
    slope, rate = struct.unpack("<ff", take(8, "slope and rate"))
    names = []
    for _ in range(ni + no):
        n = take(1, "names")[0]
        names.append(take(n, "names").decode())
    acts = {v: k for k, v in ACTIVATIONS.items()}
    if act not in acts:
        raise FormatError(f"{where}: unknown activation {act}")
    in_mean, in_std = floats((ni,), "input mean"), floats((ni,), "input std")
    out_mean, out_std = floats((no,), "output mean"), floats((no,), "output std")
    layers, fan_in = [], ni
    for h in hidden:
        layers.append((floats((3 * h, fan_in), "W_ih"), floats((3 * h, h), "W_hh"), floats((3 * h,), "b_ih"),
                       floats((3 * h,), "b_hh")))
        fan_in = h
    dense_w, dense_b = floats((no, fan_in), "dense W"), floats((no,), "dense b")
    spec = WeightsSpec(names[:ni], names[ni:], hidden, acts[act], float(slope), float(rate), in_mean, in_std, out_mean,
                       out_std, layers, dense_w, dense_b, version=version)
    if version >= 2:
        flags = u32("flags")
        if flags & ~(WEIGHTS_FLAG_VARIANCE | WEIGHTS_FLAG_MIRROR):
            raise FormatError(f"{where}: unknown flags 0x{flags:x}")
        spec.mirror_trained = bool(flags & WEIGHTS_FLAG_MIRROR)
        spec.input_min, spec.input_max = floats((ni,), "input min"), floats((ni,), "input max")
        if flags & WEIGHTS_FLAG_VARIANCE:
            spec.var_w, spec.var_b = floats((no, fan_in), "variance W"), floats((no,), "variance b")
            spec.var_scale = floats((no,), "variance scale")
    (crc,) = struct.unpack("<I", take(4, "checksum"))
    if crc != zlib.crc32(b[: pos - 4]):
        raise FormatError(f"{where}: bad checksum")
    if pos != len(b):
        raise FormatError(f"{where}: {len(b) - pos} bytes after the checksum")
    return spec


def read_weights(path) -> WeightsSpec:
    return decode_weights(pathlib.Path(path).read_bytes(), str(path))
