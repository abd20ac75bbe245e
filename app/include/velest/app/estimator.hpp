#pragma once
/// @file
/// One 5 ms cycle of velest, independent of where the frames come from (the
/// SocketCAN ring on the car, a candump log in `velest replay`) and of the
/// clock: push the decoded messages received since the last cycle, then
/// step() at the grid instant. Inside: the zero-order hold, the baseline MKF,
/// the GRU (when a weights file was accepted) and the output selection.
///
/// Output selection (EstimatorConfig::policy):
/// - kMkf: the MKF always;
/// - kGru: the GRU only; invalid while the GRU cannot run;
/// - kGruWithFallback (default): the GRU when it is loaded, warmed up (its
///   first `gru_warmup_steps` cycles after start are the paper's 1 s
///   set-up period) and every one of its inputs is fresh (held sample younger
///   than `gru_max_input_age_ns`, so a dead inverter or a frozen feed cannot
///   drive the network); otherwise the MKF. The estimate frame's `source`
///   field says which one was sent.
/// A network with only some outputs (e.g. vx and vy): the other states are
/// the MKF's, and `source` is kFused instead of kGru. A network trained at a
/// rate that divides the loop's (100 Hz in the 200 Hz loop) steps every n-th
/// cycle, on the zero-order hold at the instants velest-features sampled;
/// its outputs hold in between and gru_warmup_steps counts its own steps.
/// The GRU keeps running on held values while it is not selected, so its
/// hidden state stays current and it can take over again as soon as its
/// inputs are fresh.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <variant>

#include "velest/app/car.hpp"
#include "velest/app/frontend.hpp"
#include "velest/drivers/can_layout.hpp"
#include "velest/drivers/velest_db.hpp"
#include "velest/estimation/mkf.hpp"
#include "velest/estimation/zoh.hpp"
#include "velest/nn/gru.hpp"
#include "velest/nn/gru_fixed.hpp"
#include "velest/platform/realtime.hpp"

namespace velest::app {

enum class OutputPolicy : std::uint8_t { kMkf, kGru, kGruWithFallback };

struct EstimatorConfig {
  OutputPolicy policy{OutputPolicy::kGruWithFallback};
  std::uint32_t gru_warmup_steps{200};
  estimation::TimeNs gru_max_input_age_ns{50'000'000};
  /// While the MKF finds one IMU frozen (repeating identical readings) and the
  /// other healthy, the network's inputs of the frozen one get the healthy
  /// one's readings (a frozen IMU otherwise feeds it a constant it never saw).
  bool gru_substitute_frozen_imu{true};
};

/// The states velest publishes, in nn::Output order (vx, vy, yaw rate, ax, ay).
struct Estimate {
  estimation::TimeNs t_ns{0};
  drivers::EstimatorSource source{drivers::EstimatorSource::kNone};
  std::array<double, nn::kOutputCount> value{};
  std::array<bool, nn::kOutputCount> valid{};
  /// 1-sigma uncertainty; NaN when the source gives none.
  std::array<double, nn::kOutputCount> std_dev{};
  /// Both estimators, whatever was selected (for logs and evaluation).
  std::array<double, nn::kOutputCount> mkf{};
  std::array<double, nn::kOutputCount> gru{};
  bool gru_ran{false};     ///< the network stepped this cycle
  bool gru_usable{false};  ///< warmed up and every input fresh
};

struct EstimatorCounters {
  std::uint64_t steps{0};
  std::uint64_t gru_steps{0};
  std::uint64_t gru_refused_input{0};    ///< a network input was not finite: the network did not step
  std::uint64_t gru_stale_input{0};      ///< cycles with a network input older than the limit
  std::uint64_t fallback_to_mkf{0};      ///< kGruWithFallback cycles that sent the MKF
  std::uint64_t gru_imu_substituted{0};  ///< network steps with a frozen IMU's inputs from the other IMU
  std::uint64_t resets{0};               ///< reset() calls (log gaps, clock jumps)
};

/// The networks this build can run (shapes are compile-time, see nn/gru.hpp
/// and nn/gru_fixed.hpp): float or fixed point (int16 weights and
/// activations, int32 accumulation), one layer of 64 or two of 32.
using GruModel = std::variant<std::monostate, nn::Rnn1, nn::Rnn2, nn::FixedRnn1, nn::FixedRnn2>;

enum class GruPrecision : std::uint8_t { kFloat, kFixed };

/// Cycles of a `loop_rate_hz` loop per step of a network trained at
/// `model_rate_hz` (1 when equal, 2 for 100 Hz in 200 Hz), or 0 when the
/// loop rate is not a whole multiple of the model's (to 0.1%).
[[nodiscard]] std::uint32_t gru_decimation(float model_rate_hz, float loop_rate_hz) noexcept;

/// The network's inputs of one cycle, exactly as the estimator builds them
/// (velest-features writes the same for training): the signals of the ZOH
/// frame and, with `substitute_frozen_imu`, while `mkf` (already stepped on
/// `f`) finds one IMU frozen and the other healthy, the frozen IMU's inputs
/// replaced by the healthy one's. Returns true if it substituted.
VELEST_RT bool network_inputs(const estimation::ZohFrame& f, const estimation::MixedKalmanFilter& mkf,
                              bool substitute_frozen_imu, nn::SignalFrame& out) noexcept;

/// The network signals a CAN input layout carries (a car's own DBC + mapping
/// may leave some out; those would decode as 0, so a model must not use them).
[[nodiscard]] nn::SignalSet signals_of(const drivers::CanLayout& input) noexcept;

/// Loads and checks a weights file for this app (start-up only). On success
/// `model` holds the network; on failure it is left empty and the message
/// names the file and the reason (e.g. the signals of `available` it lacks).
[[nodiscard]] std::optional<std::string> load_gru(const std::string& path, float rate_hz, GruModel& model,
                                                  GruPrecision precision = GruPrecision::kFloat,
                                                  nn::SignalSet available = nn::SignalSet::all());

class Estimator {
 public:
  /// `model` may be empty (no GRU: the MKF runs alone). The estimator keeps a
  /// reference to it; it must outlive the estimator.
  Estimator(const CarConfig& car, const estimation::MkfConfig& mkf, const EstimatorConfig& config,
            GruModel& model) noexcept;

  /// One decoded message, stamped with its receive time.
  VELEST_RT InputKind push(const drivers::Message& msg, estimation::TimeNs t_ns) noexcept {
    return frontend_.push(msg, t_ns, zoh_);
  }
  /// The cycle at grid instant `t_ns`.
  VELEST_RT const Estimate& step(estimation::TimeNs t_ns) noexcept;

  /// Back to the state after construction, as after a gap or a jump of the
  /// receive stamps' clock that must not be integrated through: the MKF
  /// re-initialises, the network restarts from a zero hidden state (and warms
  /// up again), the zero-order hold forgets every sample. Counters keep
  /// running; `resets` counts the calls. Bounded, allocates nothing.
  VELEST_RT void reset() noexcept;

  [[nodiscard]] const Estimate& estimate() const noexcept { return out_; }
  [[nodiscard]] const estimation::MixedKalmanFilter& mkf() const noexcept { return mkf_; }
  [[nodiscard]] const estimation::ZeroOrderHold& zoh() const noexcept { return zoh_; }
  [[nodiscard]] const EstimatorCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] bool has_gru() const noexcept { return !std::holds_alternative<std::monostate>(model_); }
  [[nodiscard]] const EstimatorConfig& config() const noexcept { return config_; }

 private:
  VELEST_RT bool gru_inputs_fresh(const estimation::ZohFrame& f) const noexcept;

  EstimatorConfig config_;
  SensorFrontend frontend_;
  estimation::ZeroOrderHold zoh_;
  estimation::MixedKalmanFilter mkf_;
  GruModel& model_;
  nn::SignalFrame signals_{};
  std::array<float, nn::kOutputCount> gru_out_{};
  std::uint32_t gru_valid_steps_{0};
  std::uint32_t gru_decimation_{1};               ///< loop cycles per network step
  std::array<bool, nn::kOutputCount> gru_has_{};  ///< the states the network estimates
  std::uint64_t cycle_{0};
  EstimatorCounters counters_{};
  Estimate out_{};
};

}  // namespace velest::app
