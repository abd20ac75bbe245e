#pragma once
/// @file
/// velest's configuration file: the car, the CAN interface, the estimators'
/// tuning, the weights file, the output selection and the real-time set-up.
/// Every table but [vehicle] is optional and every key in it has a default;
/// a bad value or an unknown key is an error naming the key, and velest does
/// not start. app/config/fs-car.toml documents every key.

#include <string>
#include <vector>

#include "velest/app/car.hpp"
#include "velest/app/estimator.hpp"
#include "velest/estimation/mkf_config.hpp"
#include "velest/nn/kernel.hpp"
#include "velest/platform/rt_setup.hpp"

namespace velest::app {

struct CanConfig {
  std::string interface { "can0" };
  /// Optional run-time CAN database and signal mapping (empty: the built-in
  /// velest.dbc); relative paths are relative to the configuration file's folder.
  std::string dbc;
  std::string mapping;
  /// Receive socket buffer (SO_RCVBUF): room for bursts while the receive thread is preempted.
  int rcvbuf_bytes{1 << 20};
};

struct GruConfig {
  /// Weights file; empty: no network (the MKF runs alone). Relative paths are
  /// relative to the configuration file's folder.
  std::string weights;
  /// "float" or "fixed" (int16/int32 fixed point, for processors without a fast FPU).
  GruPrecision precision{GruPrecision::kFloat};
  /// The float network's kernel ("auto": the best this CPU runs; nn/include/velest/nn/kernel.hpp).
  nn::Kernel kernel{nn::best_kernel()};
};

struct AppConfig {
  std::string path;
  CarConfig car;
  CanConfig can;
  estimation::MkfConfig mkf;
  EstimatorConfig estimator;
  GruConfig gru;
  platform::RtConfig realtime;
  /// Diagnostics frames every this many cycles (20: 10 Hz at 200 Hz).
  std::uint32_t diagnostics_every{20};
  /// [estimator].max_gap_s: no frame for longer than this, or the receive
  /// stamps' clock jumping back by more, resets the estimator and moves the
  /// grid to the next frame instead of integrating through (log_time.hpp).
  estimation::TimeNs max_gap_ns{5'000'000'000};
};

/// Reads `path`. On failure returns the errors, one line each, every one naming its key.
[[nodiscard]] AppConfig load_app_config(const std::string& path, std::vector<std::string>& errors);

/// Parses configuration text (tests); `origin` names it in messages.
[[nodiscard]] AppConfig parse_app_config(std::string_view text, const std::string& origin,
                                         std::vector<std::string>& errors);

}  // namespace velest::app
