#include "velest/nn/weights.hpp"

#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include "velest/nn/crc32.hpp"
#include "velest/platform/read_file.hpp"

namespace velest::nn {
namespace {

static_assert(std::endian::native == std::endian::little, "the file formats are little-endian; add byte swapping");

std::string hex32(std::uint32_t v) {
  std::array<char, 16> buf{};
  std::snprintf(buf.data(), buf.size(), "0x%08x", v);
  return std::string{buf.data()};
}

/// Bounds-checked little-endian reader; the first failure sticks.
class Reader {
 public:
  Reader(std::span<const std::uint8_t> b, std::string_view origin) : bytes_{b}, origin_{origin} {}

  bool read_raw(void* dst, std::size_t n, std::string_view what) {
    if (error_) {
      return false;
    }
    if (bytes_.size() - pos_ < n) {
      fail(LoadErrorCode::truncated, "truncated: file ends at byte " + std::to_string(bytes_.size()) + " inside " +
                                         std::string{what} + " (needs " + std::to_string(n) + " bytes at offset " +
                                         std::to_string(pos_) + ")");
      return false;
    }
    if (n != 0) {  // an empty tensor or file: no buffer to copy from or to
      std::memcpy(dst, bytes_.data() + pos_, n);
    }
    pos_ += n;
    return true;
  }
  std::uint32_t u32(std::string_view what) {
    std::uint32_t v = 0;
    read_raw(&v, sizeof v, what);
    return v;
  }
  float f32(std::string_view what) {
    float v = 0.0F;
    read_raw(&v, sizeof v, what);
    return v;
  }
  std::vector<float> floats(std::size_t n, std::string_view what) {
    std::vector<float> v(n);
    if (read_raw(v.data(), n * sizeof(float), what)) {
      for (std::size_t i = 0; i < n; ++i) {
        if (!std::isfinite(v[i])) {
          fail(LoadErrorCode::bad_value,
               std::string{what} + "[" + std::to_string(i) + "] is not finite (" + std::to_string(v[i]) + ")");
          break;
        }
      }
    }
    return v;
  }
  std::string name(std::string_view what) {
    std::uint8_t len = 0;
    read_raw(&len, 1, what);
    std::string s(len, '\0');
    read_raw(s.data(), len, what);
    return s;
  }
  void fail(LoadErrorCode code, std::string msg) {
    if (!error_) {
      error_ = LoadError{code, std::string{origin_} + ": " + std::move(msg)};
    }
  }
  [[nodiscard]] std::size_t pos() const { return pos_; }
  std::optional<LoadError>& error() { return error_; }

 private:
  std::span<const std::uint8_t> bytes_;
  std::string_view origin_;
  std::size_t pos_ = 0;
  std::optional<LoadError> error_;
};

class Writer {
 public:
  void raw(const void* p, std::size_t n) {
    const auto* b = static_cast<const std::uint8_t*>(p);
    out_.insert(out_.end(), b, b + n);
  }
  void u32(std::uint32_t v) { raw(&v, sizeof v); }
  void f32(float v) { raw(&v, sizeof v); }
  void floats(const std::vector<float>& v) { raw(v.data(), v.size() * sizeof(float)); }
  void name(std::string_view s) {
    const auto len = static_cast<std::uint8_t>(s.size());
    raw(&len, 1);
    raw(s.data(), len);
  }
  std::vector<std::uint8_t>& bytes() { return out_; }

 private:
  std::vector<std::uint8_t> out_;
};

bool positive(const std::vector<float>& v) {
  for (const float x : v) {
    if (!(x > 0.0F)) {
      return false;
    }
  }
  return true;
}

}  // namespace

std::string ModelSpec::describe() const {
  std::string s;
  std::size_t in = inputs.size();
  for (std::size_t l = 0; l < layers.size(); ++l) {
    s += (l == 0 ? "GRU(" : "+GRU(") + std::to_string(in) + "->" + std::to_string(layers[l].hidden_size) + ")";
    in = layers[l].hidden_size;
  }
  s += "+Dense(" + std::to_string(in) + "->" + std::to_string(outputs.size()) + ")";
  if (has_variance) {
    s += "+Variance(" + std::to_string(in) + "->" + std::to_string(outputs.size()) + ")";
  }
  s += ", " + std::string{name(activation)};
  if (activation == Activation::leaky_relu) {
    s += " (slope " + std::to_string(leaky_slope) + ")";
  }
  s += ", " + std::to_string(sample_rate_hz) + " Hz";
  if (mirror_trained) {
    s += ", trained on mirror images";
  }
  return s;
}

static std::optional<LoadError> parse_body(std::span<const std::uint8_t> bytes, std::string_view origin,
                                           ModelSpec& out) {
  Reader r{bytes, origin};
  out = ModelSpec{};
  std::array<char, 8> magic{};
  r.read_raw(magic.data(), magic.size(), "magic");
  if (r.error()) {
    return r.error();
  }
  if (magic != kWeightsMagic) {
    return LoadError{LoadErrorCode::bad_magic, std::string{origin} + ": not a velest weights file (no VELESTNN magic)"};
  }
  const std::uint32_t version = r.u32("version");
  if (!r.error() && (version < kWeightsOldestVersion || version > kWeightsVersion)) {
    return LoadError{LoadErrorCode::bad_version, std::string{origin} + ": weights file version " +
                                                     std::to_string(version) + ", this build reads versions " +
                                                     std::to_string(kWeightsOldestVersion) + " to " +
                                                     std::to_string(kWeightsVersion)};
  }
  out.version = version;
  const std::uint32_t n_in = r.u32("n_inputs");
  const std::uint32_t n_out = r.u32("n_outputs");
  const std::uint32_t n_layers = r.u32("n_layers");
  if (r.error()) {
    return r.error();
  }
  if (n_in == 0 || n_in > kSignalCount || n_out == 0 || n_out > kOutputCount || n_layers == 0 ||
      n_layers > kMaxLayers) {
    r.fail(LoadErrorCode::bad_value, "impossible sizes: " + std::to_string(n_in) + " inputs, " + std::to_string(n_out) +
                                         " outputs, " + std::to_string(n_layers) + " layers (limits " +
                                         std::to_string(kSignalCount) + ", " + std::to_string(kOutputCount) + ", " +
                                         std::to_string(kMaxLayers) + ")");
    return r.error();
  }
  std::vector<std::size_t> hidden;
  for (std::uint32_t l = 0; l < n_layers; ++l) {
    const std::uint32_t h = r.u32("hidden sizes");
    if (!r.error() && (h == 0 || h > kMaxHidden)) {
      r.fail(LoadErrorCode::bad_value, "layer " + std::to_string(l) + " has hidden size " + std::to_string(h));
    }
    hidden.push_back(h);
  }
  const std::uint32_t act = r.u32("activation");
  if (!r.error() && act > 1) {
    r.fail(LoadErrorCode::bad_value, "unknown candidate activation " + std::to_string(act) + " (0 tanh, 1 leaky-ReLU)");
  }
  out.activation = static_cast<Activation>(act);
  out.leaky_slope = r.f32("leaky slope");
  out.sample_rate_hz = r.f32("sample rate");
  if (!r.error() && !(out.sample_rate_hz > 0.0F && out.sample_rate_hz < 1e5F)) {
    r.fail(LoadErrorCode::bad_value, "sample rate " + std::to_string(out.sample_rate_hz) + " Hz");
  }
  if (!r.error() && !(std::isfinite(out.leaky_slope) && out.leaky_slope >= 0.0F && out.leaky_slope < 1.0F)) {
    r.fail(LoadErrorCode::bad_value, "leaky-ReLU slope " + std::to_string(out.leaky_slope) + " is not in [0, 1)");
  }
  for (std::uint32_t i = 0; i < n_in && !r.error(); ++i) {
    const std::string n = r.name("input names");
    const auto s = signal_from_name(n);
    if (!r.error() && !s) {
      r.fail(LoadErrorCode::unknown_name,
             "input " + std::to_string(i) + " is '" + n +
                 "', which is not a signal velest knows (nn/include/velest/nn/features.hpp)");
    }
    out.inputs.push_back(s.value_or(Signal::imu1_ax));
  }
  for (std::uint32_t i = 0; i < n_out && !r.error(); ++i) {
    const std::string n = r.name("output names");
    const auto o = output_from_name(n);
    if (!r.error() && !o) {
      r.fail(LoadErrorCode::unknown_name,
             "output " + std::to_string(i) + " is '" + n + "', not one of vx, vy, yaw_rate, ax, ay");
    }
    out.outputs.push_back(o.value_or(Output::vx));
  }
  if (r.error()) {
    return r.error();
  }
  out.input_mean = r.floats(n_in, "input mean");
  out.input_std = r.floats(n_in, "input std");
  out.output_mean = r.floats(n_out, "output mean");
  out.output_std = r.floats(n_out, "output std");
  if (!r.error() && (!positive(out.input_std) || !positive(out.output_std))) {
    r.fail(LoadErrorCode::bad_value, "a normalisation std is not positive");
  }
  std::size_t in = n_in;
  for (std::size_t l = 0; l < n_layers && !r.error(); ++l) {
    GruLayerWeights w;
    w.input_size = in;
    w.hidden_size = hidden[l];
    const std::string tag = "layer " + std::to_string(l) + " ";
    w.w_ih = r.floats(3 * w.hidden_size * in, tag + "W_ih");
    w.w_hh = r.floats(3 * w.hidden_size * w.hidden_size, tag + "W_hh");
    w.b_ih = r.floats(3 * w.hidden_size, tag + "b_ih");
    w.b_hh = r.floats(3 * w.hidden_size, tag + "b_hh");
    in = w.hidden_size;
    out.layers.push_back(std::move(w));
  }
  out.dense_w = r.floats(n_out * in, "dense W");
  out.dense_b = r.floats(n_out, "dense b");
  if (version >= 2) {
    const std::uint32_t flags = r.u32("flags");
    if (!r.error() && (flags & ~(kWeightsFlagVariance | kWeightsFlagMirror)) != 0) {
      r.fail(LoadErrorCode::bad_value,
             "unknown flags " + hex32(flags) + " (bit 0: variance head, bit 1: trained on mirror images)");
    }
    out.mirror_trained = (flags & kWeightsFlagMirror) != 0;
    out.input_min = r.floats(n_in, "input min");
    out.input_max = r.floats(n_in, "input max");
    for (std::size_t i = 0; i < out.input_min.size() && i < out.input_max.size() && !r.error(); ++i) {
      if (!(out.input_min[i] <= out.input_max[i])) {
        r.fail(LoadErrorCode::bad_value, "input " + std::to_string(i) + "'s range is empty (min " +
                                             std::to_string(out.input_min[i]) + " > max " +
                                             std::to_string(out.input_max[i]) + ")");
      }
    }
    out.has_variance = (flags & kWeightsFlagVariance) != 0;
    if (out.has_variance) {
      out.var_w = r.floats(n_out * in, "variance W");
      out.var_b = r.floats(n_out, "variance b");
      out.var_scale = r.floats(n_out, "variance scale");
      if (!r.error() && !positive(out.var_scale)) {
        r.fail(LoadErrorCode::bad_value, "a variance scale is not positive");
      }
    }
  } else {
    out.input_min.assign(n_in, std::numeric_limits<float>::lowest());
    out.input_max.assign(n_in, std::numeric_limits<float>::max());
  }
  const std::size_t body_end = r.pos();
  const std::uint32_t stored = r.u32("checksum");
  if (r.error()) {
    return r.error();
  }
  const std::uint32_t computed = crc32(bytes.first(body_end));
  if (stored != computed) {
    return LoadError{LoadErrorCode::bad_checksum,
                     std::string{origin} + ": bad checksum: stored " + hex32(stored) + ", computed " + hex32(computed)};
  }
  if (r.pos() != bytes.size()) {
    return LoadError{LoadErrorCode::trailing_bytes,
                     std::string{origin} + ": " + std::to_string(bytes.size() - r.pos()) + " bytes after the checksum"};
  }
  return std::nullopt;
}

std::optional<LoadError> parse_weights(std::span<const std::uint8_t> bytes, std::string_view origin, ModelSpec& out) {
  auto err = parse_body(bytes, origin, out);
  if (!err || err->code == LoadErrorCode::truncated || err->code == LoadErrorCode::bad_magic ||
      err->code == LoadErrorCode::bad_version || err->code == LoadErrorCode::bad_checksum) {
    return err;
  }
  // A content error in a file whose checksum does not match is corruption,
  // not a strange model: say so.
  if (bytes.size() >= 4) {
    std::uint32_t stored = 0;
    std::memcpy(&stored, bytes.data() + bytes.size() - 4, 4);
    const std::uint32_t computed = crc32(bytes.first(bytes.size() - 4));
    if (stored != computed) {
      return LoadError{LoadErrorCode::bad_checksum, std::string{origin} + ": bad checksum: last 4 bytes " +
                                                        hex32(stored) + ", computed " + hex32(computed) + " (" +
                                                        err->message + ")"};
    }
  }
  return err;
}

std::optional<LoadError> load_weights_file(const std::string& path, ModelSpec& out) {
  std::vector<std::uint8_t> bytes;
  if (const auto err = platform::read_file(path, bytes)) {
    return LoadError{LoadErrorCode::io, path + ": " + *err};
  }
  return parse_weights(bytes, path, out);
}

std::vector<std::uint8_t> serialize_weights(const ModelSpec& spec) {
  Writer w;
  w.raw(kWeightsMagic.data(), kWeightsMagic.size());
  w.u32(spec.version);
  w.u32(static_cast<std::uint32_t>(spec.inputs.size()));
  w.u32(static_cast<std::uint32_t>(spec.outputs.size()));
  w.u32(static_cast<std::uint32_t>(spec.layers.size()));
  for (const auto& l : spec.layers) {
    w.u32(static_cast<std::uint32_t>(l.hidden_size));
  }
  w.u32(static_cast<std::uint32_t>(spec.activation));
  w.f32(spec.leaky_slope);
  w.f32(spec.sample_rate_hz);
  for (const Signal s : spec.inputs) {
    w.name(name(s));
  }
  for (const Output o : spec.outputs) {
    w.name(name(o));
  }
  w.floats(spec.input_mean);
  w.floats(spec.input_std);
  w.floats(spec.output_mean);
  w.floats(spec.output_std);
  for (const auto& l : spec.layers) {
    w.floats(l.w_ih);
    w.floats(l.w_hh);
    w.floats(l.b_ih);
    w.floats(l.b_hh);
  }
  w.floats(spec.dense_w);
  w.floats(spec.dense_b);
  if (spec.version >= 2) {
    w.u32((spec.has_variance ? kWeightsFlagVariance : 0U) | (spec.mirror_trained ? kWeightsFlagMirror : 0U));
    const auto range = [&spec](const std::vector<float>& v, float missing) {
      return v.size() == spec.inputs.size() ? v : std::vector<float>(spec.inputs.size(), missing);
    };
    w.floats(range(spec.input_min, std::numeric_limits<float>::lowest()));
    w.floats(range(spec.input_max, std::numeric_limits<float>::max()));
    if (spec.has_variance) {
      w.floats(spec.var_w);
      w.floats(spec.var_b);
      w.floats(spec.var_scale);
    }
  }
  w.u32(crc32(w.bytes()));
  return std::move(w.bytes());
}

std::optional<LoadError> check_runnable(const ModelSpec& spec, SignalSet available, float app_rate_hz,
                                        std::string_view origin) {
  std::string missing;
  for (const Signal s : spec.inputs) {
    if (!available.contains(s)) {
      missing += (missing.empty() ? "" : ", ") + std::string{name(s)};
    }
  }
  if (!missing.empty()) {
    return LoadError{LoadErrorCode::missing_signal,
                     std::string{origin} + ": the model needs signals this configuration cannot build: " + missing};
  }
  if (std::fabs(spec.sample_rate_hz - app_rate_hz) > 1e-3F * app_rate_hz) {
    return LoadError{LoadErrorCode::sample_rate, std::string{origin} + ": the model was trained at " +
                                                     std::to_string(spec.sample_rate_hz) + " Hz, the app runs at " +
                                                     std::to_string(app_rate_hz) + " Hz"};
  }
  return std::nullopt;
}

}  // namespace velest::nn
