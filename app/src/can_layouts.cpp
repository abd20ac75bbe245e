#include "velest/app/can_layouts.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <optional>

#include "velest/drivers/candump.hpp"
#include "velest/drivers/codec.hpp"
#include "velest/drivers/dbc_loader.hpp"
#include "velest/drivers/velest_db.hpp"

namespace velest::app {
namespace {

using drivers::CanLayout;

std::string hex_id(std::uint32_t id) {
  std::array<char, 16> b{};
  const bool ext = (id & drivers::CanFrame::kEffFlag) != 0U;
  std::snprintf(b.data(), b.size(), ext ? "0x%08X" : "0x%03X", id & ~drivers::CanFrame::kEffFlag);
  return b.data();
}

// The frames of `from` that velest sends.
CanLayout sent_frames(const CanLayout& from) {
  CanLayout out;
  for (std::size_t i = 0; i < from.message_count; ++i) {
    if (drivers::sent_by_velest(from.messages[i].kind)) {
      out.messages[out.message_count++] = from.messages[i];
    }
  }
  return out;
}

std::string describe(const CanLayout& l, std::size_t i) {
  return std::string{drivers::name_view(l.messages[i].name)} + " (" + hex_id(l.messages[i].id) + ")";
}

}  // namespace

const CanLayouts& builtin_can_layouts() noexcept {
  static const CanLayouts layouts{drivers::default_layout(), drivers::default_layout(), "velest.dbc (built in)"};
  return layouts;
}

std::vector<std::string> load_can_layouts(const CanConfig& can, const std::string& config_path, CanLayouts& out) {
  std::vector<std::string> errors;
  if (can.dbc.empty()) {
    if (!can.mapping.empty()) {
      errors.push_back(config_path + ": [can].mapping: a signal mapping needs [can].dbc");
      return errors;
    }
    out = builtin_can_layouts();
    return errors;
  }
  CanLayout loaded;
  drivers::LayoutLoadError err;
  if (!drivers::load_can_layout_files(can.dbc.c_str(), can.mapping.c_str(), loaded, err)) {
    using W = drivers::LayoutLoadError::Where;
    const std::string& file = err.where == W::kMapping ? can.mapping : can.dbc;
    const char* key = err.where == W::kMapping ? "[can].mapping" : "[can].dbc";
    errors.push_back(config_path + ": " + key + ": " + file + (err.line > 0 ? ":" + std::to_string(err.line) : "") +
                     ": " + std::string{err.text()});
    return errors;
  }
  // Input: the whole database (a log captured on the car holds velest's own
  // frames too; they decode, and the estimator ignores them).
  out.input = loaded;
  const CanLayout own_outputs = sent_frames(loaded);
  const CanLayout builtin_outputs = sent_frames(drivers::default_layout());
  // VELEST_DIAG_NETWORK_RUN was added to velest-can-2.0 later: a DBC without it (velest-can-1.0's, or a
  // team's written before it) is complete, and that frame is not sent (Pipeline::cycle skips it).
  std::string missing;
  for (std::size_t i = 0; i < builtin_outputs.message_count; ++i) {
    const auto& m = builtin_outputs.messages[i];
    if (own_outputs.index_of(m.kind, m.instance) < 0 && m.kind != drivers::MessageKind::kDiagNetworkRun) {
      missing += (missing.empty() ? "" : ", ") + std::string{drivers::kind_name(m.kind)};
    }
  }
  if (own_outputs.message_count == 0) {
    out.output = drivers::default_layout();
  } else if (missing.empty()) {
    out.output = loaded;
  } else {
    errors.push_back(config_path + ": [can].dbc: " + can.dbc +
                     " maps some of velest's output frames but not all (missing: " + missing +
                     "); map all of them or none (then velest.dbc's are sent)");
    return errors;
  }
  for (std::size_t i = 0; i < out.output.message_count; ++i) {
    if (!drivers::sent_by_velest(out.output.messages[i].kind)) {
      continue;
    }
    const int clash = out.input.find(out.output.messages[i].id);
    if (clash >= 0 && !drivers::sent_by_velest(out.input.messages[static_cast<std::size_t>(clash)].kind)) {
      errors.push_back(config_path + ": [can].dbc: input frame " +
                       describe(out.input, static_cast<std::size_t>(clash)) +
                       " has the identifier of velest's output frame " + describe(out.output, i));
    }
  }
  if (own_outputs.message_count == loaded.message_count) {
    errors.push_back(config_path + ": [can].dbc: " + can.dbc + " maps no sensor frame");
  }
  out.source = can.dbc + (can.mapping.empty() ? "" : " + " + can.mapping) + "; outputs from " +
               (own_outputs.message_count == 0 ? std::string{"velest.dbc (built in)"} : can.dbc);
  return errors;
}

LogLayoutCheck check_log_layout(const std::string& path, const drivers::CanLayout& input) {
  drivers::CandumpReader log;
  if (path == "-" || !log.open(path.c_str())) {
    return {};
  }
  return check_log_layout(log, input);
}

LogLayoutCheck check_log_layout(drivers::CandumpReader& log, const drivers::CanLayout& input) {
  LogLayoutCheck c;
  drivers::Decoder decoder{input};
  struct Last {
    std::int64_t t_ns;
    double rpm;
  };
  std::array<std::optional<Last>, drivers::Inverter::kInstances> last{};
  constexpr std::int64_t kMinDtNs = 5'000'000;  // frames closer than this: as if 5 ms apart (receive jitter)
  drivers::CandumpRecord r;
  for (std::size_t frames = 0; frames < kLayoutCheckFrames && c.pairs < kLayoutCheckPairs && log.next(r); ++frames) {
    const drivers::DecodeResult d = decoder.decode(r.frame);
    const auto* inv = d.get<drivers::Inverter>();
    if (inv == nullptr || inv->instance >= last.size()) {
      continue;
    }
    const Last now{r.timestamp_ns, static_cast<double>(inv->motor_speed_rpm)};
    auto& prev = last[inv->instance];
    if (prev && now.t_ns >= prev->t_ns && now.t_ns - prev->t_ns <= kLayoutCheckMaxGapNs) {
      ++c.pairs;
      const double dt_s = static_cast<double>(std::max(now.t_ns - prev->t_ns, kMinDtNs)) * 1e-9;
      if (std::abs(now.rpm - prev->rpm) > kLayoutCheckMaxRpmPerS * dt_s) {
        ++c.jumps;
      }
    }
    prev = now;
  }
  return c;
}

std::string log_layout_error(const std::string& path, const LogLayoutCheck& c, const CanLayouts& layouts) {
  const bool from_stdin = path == "-";
  return (from_stdin ? std::string{"stdin"} : path) + ": " + std::to_string(c.jumps) + " of the first " +
         std::to_string(c.pairs) +
         " consecutive inverter frames change the motor speed faster than a motor can (over " +
         std::to_string(static_cast<long long>(kLayoutCheckMaxRpmPerS)) +
         " rpm/s): the log is not in the CAN layout this configuration decodes (" + layouts.source +
         "; velest's own is " + std::string{drivers::kDbcVersion} +
         "). A velest-can-1.0 log reads so (drivers/README.md, \"Layout versions\"): convert it once with "
         "velest-import candump --config car-1.0.toml --out new/drive " +
         (from_stdin ? std::string{"<the log>"} : path) +
         ", car-1.0.toml being the car file with [can] dbc = \".../drivers/legacy/velest-can-1.0.dbc\", or "
         "read it with that configuration";
}

}  // namespace velest::app
