#pragma once
/// @file
/// velest's own CAN frames: the estimate (three frames every cycle) and the
/// diagnostics (kDiagnosticsFrames frames at every `diagnostics_every`-th grid instant), encoded with
/// the drivers' codecs from drivers/velest.dbc, alive counters included.

#include <array>
#include <cstddef>
#include <cstdint>

#include "velest/app/estimator.hpp"
#include "velest/drivers/can_frame.hpp"
#include "velest/drivers/codec.hpp"
#include "velest/platform/realtime.hpp"
#include "velest/platform/telemetry.hpp"

namespace velest::app {

/// What the diagnostics frames report besides the estimator's own state.
struct DiagnosticsInput {
  platform::TimingSummary timing{};
  drivers::LoopState loop_state{drivers::LoopState::kInit};
  std::uint64_t decode_errors{0};
  std::uint64_t bus_errors{0};
  std::uint64_t ring_overflows{0};
  std::uint32_t model_id{0};                                        ///< CRC-32 of the weights file, 0: no network
  std::uint16_t config_id{0};                                       ///< low 16 bits of the configuration file's CRC-32
  drivers::NnPrecision nn_precision{drivers::NnPrecision::kFloat};  ///< [gru] precision
};

inline constexpr std::size_t kEstimateFrames = 3;
/// VELEST_DIAG_TIMING, _STATUS, _IDENT, _NETWORK and _NETWORK_RUN.
inline constexpr std::size_t kDiagnosticsFrames = 5;

class OutputEncoder {
 public:
  /// `layout` (velest.dbc's, or the car's DBC when it maps velest's frames) must outlive the encoder.
  explicit OutputEncoder(const drivers::CanLayout& layout = drivers::default_layout()) noexcept : enc_{layout} {}

  VELEST_RT void estimate(const Estimate& e, std::array<drivers::CanFrame, kEstimateFrames>& out) noexcept;
  /// `sequence`: the diagnostics instant's index (grid index / diagnostics_every), the frames' alive counter.
  VELEST_RT void diagnostics(const Estimator& est, const DiagnosticsInput& in, std::uint64_t sequence,
                             std::array<drivers::CanFrame, kDiagnosticsFrames>& out) noexcept;

 private:
  drivers::Encoder enc_;
};

}  // namespace velest::app
