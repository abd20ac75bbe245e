#include "velest/nn/feature_file.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include "velest/nn/crc32.hpp"
#include "velest/platform/read_file.hpp"

namespace velest::nn {
namespace {

bool valid_name(std::string_view n) {
  if (n.empty()) {
    return false;
  }
  for (const char c : n) {
    if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '.')) {
      return false;
    }
  }
  return true;
}

void put_bytes(std::vector<std::uint8_t>& out, const void* p, std::size_t n) {
  const std::size_t at = out.size();
  out.resize(at + n);
  if (n != 0) {
    std::memcpy(out.data() + at, p, n);
  }
}

template <typename T>
void put(std::vector<std::uint8_t>& out, T v) {
  put_bytes(out, &v, sizeof v);
}

void put_string8(std::vector<std::uint8_t>& out, std::string_view s) {
  if (s.size() > 255) {
    throw std::invalid_argument("feature file: name or unit longer than 255 bytes: " + std::string{s});
  }
  put(out, static_cast<std::uint8_t>(s.size()));
  put_bytes(out, s.data(), s.size());
}

class Cursor {
 public:
  Cursor(std::span<const std::uint8_t> b, std::string_view origin) : b_{b}, origin_{origin} {}
  bool get(void* dst, std::size_t n, std::string_view what) {
    if (err_) {
      return false;
    }
    if (b_.size() - pos_ < n) {
      err_ = LoadError{LoadErrorCode::truncated, std::string{origin_} + ": truncated: ends at byte " +
                                                     std::to_string(b_.size()) + " inside " + std::string{what}};
      return false;
    }
    if (n != 0) {  // a table of zero rows has no data buffer (dst may be null)
      std::memcpy(dst, b_.data() + pos_, n);
    }
    pos_ += n;
    return true;
  }
  template <typename T>
  T get(std::string_view what) {
    T v{};
    get(&v, sizeof v, what);
    return v;
  }
  template <typename Len>
  std::string str(std::string_view what) {
    const auto n = get<Len>(what);
    std::string s(n, '\0');
    get(s.data(), n, what);
    return s;
  }
  void fail(LoadErrorCode c, const std::string& m) {
    if (!err_) {
      err_ = LoadError{c, std::string{origin_} + ": " + m};
    }
  }
  std::optional<LoadError>& error() { return err_; }
  [[nodiscard]] std::size_t pos() const { return pos_; }

 private:
  std::span<const std::uint8_t> b_;
  std::string_view origin_;
  std::size_t pos_ = 0;
  std::optional<LoadError> err_;
};

}  // namespace

std::optional<std::size_t> FeatureTable::column(std::string_view name) const noexcept {
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (columns[i].name == name) {
      return i;
    }
  }
  return std::nullopt;
}

void FeatureTable::append_row(std::span<const float> row) {
  if (row.size() != columns.size()) {
    throw std::invalid_argument("feature file: row of " + std::to_string(row.size()) + " values for " +
                                std::to_string(columns.size()) + " columns");
  }
  data.insert(data.end(), row.begin(), row.end());
}

std::vector<FeatureColumn> standard_columns(std::span<const Signal> inputs, std::span<const Output> targets,
                                            std::span<const Output> truth) {
  std::vector<FeatureColumn> c;
  for (const Signal s : inputs) {
    c.push_back({std::string{name(s)}, std::string{unit(s)}});
  }
  for (const Output o : targets) {
    c.push_back({std::string{kTargetPrefix} + std::string{name(o)}, std::string{unit(o)}});
  }
  for (const Output o : truth) {
    c.push_back({std::string{kTruthPrefix} + std::string{name(o)}, std::string{unit(o)}});
  }
  return c;
}

std::vector<std::uint8_t> encode_feature_file(const FeatureTable& t) {
  if (t.columns.empty() || t.data.size() % t.columns.size() != 0) {
    throw std::invalid_argument("feature file: no columns, or data is not whole rows");
  }
  for (const auto& c : t.columns) {
    if (!valid_name(c.name)) {
      throw std::invalid_argument("feature file: column name '" + c.name + "' is not [a-z0-9_.]+");
    }
  }
  if (t.meta.size() > 65535) {
    throw std::invalid_argument("feature file: meta text longer than 65535 bytes");
  }
  std::vector<std::uint8_t> out;
  out.reserve(64 + t.columns.size() * 32 + t.meta.size() + t.data.size() * sizeof(float));
  put_bytes(out, kFeatureMagic.data(), kFeatureMagic.size());
  put(out, kFeatureVersion);
  put(out, t.sample_rate_hz);
  put(out, t.t0_s);
  put(out, static_cast<std::uint64_t>(t.rows()));
  put(out, static_cast<std::uint32_t>(t.columns.size()));
  for (const auto& c : t.columns) {
    put_string8(out, c.name);
    put_string8(out, c.unit);
  }
  put(out, static_cast<std::uint16_t>(t.meta.size()));
  put_bytes(out, t.meta.data(), t.meta.size());
  put_bytes(out, t.data.data(), t.data.size() * sizeof(float));
  put(out, crc32(out));
  return out;
}

std::optional<LoadError> decode_feature_file(std::span<const std::uint8_t> bytes, std::string_view origin,
                                             FeatureTable& out) {
  out = FeatureTable{};
  Cursor c{bytes, origin};
  std::array<char, 8> magic{};
  c.get(magic.data(), magic.size(), "magic");
  if (!c.error() && magic != kFeatureMagic) {
    c.fail(LoadErrorCode::bad_magic, "not a velest feature file (no VELESTFT magic)");
  }
  const auto version = c.get<std::uint32_t>("version");
  if (!c.error() && version != kFeatureVersion) {
    c.fail(LoadErrorCode::bad_version,
           "feature file version " + std::to_string(version) + ", this build reads " + std::to_string(kFeatureVersion));
  }
  out.sample_rate_hz = c.get<double>("sample rate");
  out.t0_s = c.get<double>("t0");
  const auto rows = c.get<std::uint64_t>("rows");
  const auto cols = c.get<std::uint32_t>("columns");
  if (!c.error() && (cols == 0 || cols > 4096 || !(out.sample_rate_hz > 0.0))) {
    c.fail(LoadErrorCode::bad_value,
           std::to_string(cols) + " columns at " + std::to_string(out.sample_rate_hz) + " Hz");
  }
  for (std::uint32_t i = 0; i < cols && !c.error(); ++i) {
    FeatureColumn col;
    col.name = c.str<std::uint8_t>("column name");
    col.unit = c.str<std::uint8_t>("column unit");
    if (!c.error() && !valid_name(col.name)) {
      c.fail(LoadErrorCode::bad_value, "column " + std::to_string(i) + " has an invalid name '" + col.name + "'");
    }
    out.columns.push_back(std::move(col));
  }
  out.meta = c.str<std::uint16_t>("meta");
  if (c.error()) {
    return c.error();
  }
  const std::size_t remaining = bytes.size() - c.pos();
  if (remaining < 4 || rows > (remaining - 4) / (sizeof(float) * cols)) {
    c.fail(LoadErrorCode::truncated, "truncated: header says " + std::to_string(rows) + " rows x " +
                                         std::to_string(cols) + " columns, the file holds " +
                                         std::to_string(remaining) + " bytes of data and checksum");
    return c.error();
  }
  out.data.resize(static_cast<std::size_t>(rows) * cols);
  c.get(out.data.data(), out.data.size() * sizeof(float), "data");
  const std::size_t body = c.pos();
  const auto stored = c.get<std::uint32_t>("checksum");
  if (c.error()) {
    return c.error();
  }
  if (stored != crc32(bytes.first(body))) {
    return LoadError{LoadErrorCode::bad_checksum, std::string{origin} + ": bad checksum"};
  }
  if (c.pos() != bytes.size()) {
    return LoadError{LoadErrorCode::trailing_bytes,
                     std::string{origin} + ": " + std::to_string(bytes.size() - c.pos()) + " bytes after the checksum"};
  }
  return std::nullopt;
}

std::optional<LoadError> write_feature_file(const std::string& path, const FeatureTable& table) {
  const auto bytes = encode_feature_file(table);
  std::ofstream f{path, std::ios::binary | std::ios::trunc};
  if (!f) {
    return LoadError{LoadErrorCode::io, path + ": cannot create: " + std::strerror(errno)};
  }
  f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  f.close();
  if (!f) {
    return LoadError{LoadErrorCode::io, path + ": write failed"};
  }
  return std::nullopt;
}

std::optional<LoadError> read_feature_file(const std::string& path, FeatureTable& out) {
  std::vector<std::uint8_t> bytes;
  if (const auto err = platform::read_file(path, bytes)) {
    return LoadError{LoadErrorCode::io, path + ": " + *err};
  }
  return decode_feature_file(bytes, path, out);
}

}  // namespace velest::nn
