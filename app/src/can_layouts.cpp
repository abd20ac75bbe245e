#include "velest/app/can_layouts.hpp"

#include <cstdio>

#include "velest/drivers/dbc_loader.hpp"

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
  if (own_outputs.message_count == 0) {
    out.output = drivers::default_layout();
  } else if (own_outputs.message_count == builtin_outputs.message_count) {
    out.output = loaded;
  } else {
    std::string missing;
    for (std::size_t i = 0; i < builtin_outputs.message_count; ++i) {
      const auto& m = builtin_outputs.messages[i];
      if (own_outputs.index_of(m.kind, m.instance) < 0) {
        missing += (missing.empty() ? "" : ", ") + std::string{drivers::kind_name(m.kind)};
      }
    }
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

}  // namespace velest::app
