#pragma once
/// @file
/// Start-up shared by `velest run` and `velest replay`: the configuration,
/// the network, the identities sent in the diagnostics. Every failure is one
/// line naming the file and the key or the reason.

#include <array>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "velest/app/app_config.hpp"
#include "velest/app/can_layouts.hpp"
#include "velest/app/estimator.hpp"

namespace velest::app {

struct StartupOptions {
  std::string config_path;                ///< empty: the reference car (app/config/fs-car.toml)
  std::optional<std::string> weights;     ///< overrides [gru].weights ("" : no network)
  std::optional<OutputPolicy> policy;     ///< overrides [estimator].output
  std::optional<GruPrecision> precision;  ///< overrides [gru].precision
  std::optional<int> rt_priority;         ///< overrides [realtime].priority
};

struct Startup {
  AppConfig config;
  CanLayouts layouts;  ///< the frames read and sent ([can].dbc, [can].mapping)
  std::uint32_t model_id{0};
  std::uint16_t config_id{0};
  std::string gru_status;  ///< one line: what happened to the network
};

/// Fills `out` and `model`. Returns the fatal errors (empty: start). A refused
/// weights file is not fatal unless the output policy is "gru": the MKF runs
/// alone and gru_status says why.
[[nodiscard]] std::vector<std::string> start_up(const StartupOptions& opts, Startup& out, GruModel& model);

/// start_up(), printing each fatal error as one "velest: ..." line on stderr; false: do not start.
[[nodiscard]] bool start_up_or_report(const StartupOptions& opts, Startup& out, GruModel& model);

/// The [realtime] set-up of the calling thread (the loop), reported on stderr
/// (always when something was denied, else unless `quiet`). False: strict is
/// set and the system denied it; do not start. `degraded`: something was denied.
[[nodiscard]] bool set_up_realtime_or_report(const AppConfig& config, bool quiet, bool& degraded);

}  // namespace velest::app
