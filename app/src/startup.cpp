#include "velest/app/startup.hpp"

#include <cstdio>

#include "velest/nn/crc32.hpp"
#include "velest/platform/read_file.hpp"
#include "velest/platform/rt_setup.hpp"

namespace velest::app {
namespace {

std::optional<std::uint32_t> file_crc(const std::string& path) {
  std::vector<std::uint8_t> bytes;
  if (platform::read_file(path, bytes)) {
    return std::nullopt;
  }
  return nn::crc32(bytes);
}

}  // namespace

std::vector<std::string> start_up(const StartupOptions& opts, Startup& out, GruModel& model) {
  std::vector<std::string> errors;
  const std::string path = opts.config_path.empty() ? default_car_file() : opts.config_path;
  out.config = load_app_config(path, errors);
  if (!errors.empty()) {
    return errors;
  }
  errors = load_can_layouts(out.config.can, out.config.path, out.layouts);
  if (!errors.empty()) {
    return errors;
  }
  if (const auto crc = file_crc(path)) {
    out.config_id = static_cast<std::uint16_t>(*crc & 0xFFFFU);
  }
  if (opts.weights) {
    out.config.gru.weights = *opts.weights;
  }
  if (opts.precision) {
    out.config.gru.precision = *opts.precision;
  }
  if (opts.policy) {
    out.config.estimator.policy = *opts.policy;
  }
  if (opts.rt_priority) {
    out.config.realtime.priority = *opts.rt_priority;
  }
  model = std::monostate{};
  if (out.config.gru.weights.empty()) {
    out.gru_status = "no network configured: the MKF runs alone";
    if (out.config.estimator.policy == OutputPolicy::kGru) {
      errors.push_back(path + ": [estimator].output is \"gru\" but no weights file is configured ([gru].weights)");
    }
    return errors;
  }
  nn::select_kernel(out.config.gru.kernel);  // parse_kernel made sure it runs here
  constexpr float kRateHz = 1e9F / static_cast<float>(estimation::kGridPeriodNs);
  // The network may use only the signals the CAN layout carries (a car's own
  // mapping may leave torques out: those would decode as 0).
  if (auto err =
          load_gru(out.config.gru.weights, kRateHz, model, out.config.gru.precision, signals_of(out.layouts.input))) {
    out.gru_status = "network refused: " + *err + "; the MKF runs alone";
    if (out.config.estimator.policy == OutputPolicy::kGru) {
      errors.push_back(*err);
    }
    return errors;
  }
  out.model_id = file_crc(out.config.gru.weights).value_or(0);
  out.gru_status = "network " + out.config.gru.weights + " loaded (" +
                   (out.config.gru.precision == GruPrecision::kFixed
                        ? std::string{"fixed point"}
                        : "float, " + std::string{nn::kernel_name(out.config.gru.kernel)} + " kernel") +
                   ")";
  if (with_network(model, false, [](const auto& net) { return net.mirror_trained(); })) {
    out.gru_status += out.config.estimator.gru_mirror_average
                          ? "; trained on mirror images: averaged with its mirror image"
                          : "; trained on mirror images, run once ([estimator] gru_mirror_average = false)";
  }
  const bool has_variance = with_network(model, false, [](const auto& net) { return net.has_variance(); });
  if (out.config.estimator.policy == OutputPolicy::kFused && !has_variance) {
    out.gru_status += "; it has no variance head (a version 1 weights file?), so the fused output is the MKF alone";
  }
  return errors;
}

bool set_up_realtime_or_report(const AppConfig& config, bool quiet, bool& degraded) {
  const platform::RtReport rt = platform::setup_realtime(config.realtime);
  degraded = rt.degraded();
  if (!quiet || degraded) {
    std::fprintf(stderr, "%s", rt.to_string().c_str());
  }
  if (!rt.ok()) {
    std::fprintf(stderr, "velest: [realtime].strict is set and the system denied real-time operation\n");
  }
  return rt.ok();
}

bool start_up_or_report(const StartupOptions& opts, Startup& out, GruModel& model) {
  const auto errors = start_up(opts, out, model);
  for (const auto& e : errors) {
    std::fprintf(stderr, "velest: %s\n", e.c_str());
  }
  return errors.empty();
}

}  // namespace velest::app
