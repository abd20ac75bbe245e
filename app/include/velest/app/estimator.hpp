#pragma once
/// @file
/// One 5 ms cycle of velest, independent of where the frames come from (the
/// SocketCAN ring on the car, a candump log in `velest replay`) and of the
/// clock: push the decoded messages received since the last cycle, then
/// step() at the grid instant. Inside: the zero-order hold, the baseline MKF,
/// the GRU (when a weights file was accepted) and the output selection.
///
/// Output selection (EstimatorConfig::policy):
/// - kFused (default): one estimate, the MKF's, into which the network's
///   outputs (EstimatorConfig::fused_outputs: vx and vy by default) enter as
///   a measurement with the network's own predicted variance (times
///   fused_variance_inflation), behind the MKF's chi-square gate, every
///   network step that passes the fallback checks: the network is usable
///   (below), every input is inside its training range (widened by
///   gru_input_range_margin), and no fused output's predicted std is above
///   its gru_max_std. Otherwise, or when the gate rejects it, the filter
///   carries on with its own model. `source` is kFused after an applied
///   network update, kMkf otherwise; Estimate::network says why, and the
///   counters count it. A network without a variance head is not fused.
///   Double counting: see fused_outputs and fused_variance_inflation. The std
///   sent for a state the network went into: at least the network's own, and
///   the network's itself for fused_std_network's states (vx by default).
/// - kMkf: the MKF always;
/// - kGru: the GRU only; invalid while the GRU cannot run;
/// - kGruWithFallback: the GRU when it is loaded, warmed up (its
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
/// The GRU keeps running on held values while it is not selected. Its state
/// then integrates frozen readings, so after n network steps with a stale
/// input it counts as stale for n more fresh ones (at most its warm-up), and
/// after a warm-up or more of them its state starts over from zero and warms
/// up again (counters: gru_recovering). Measured on the sample drive, all
/// four inverters silent 5 s: without this the first fused vy after their
/// return was 4.4 of its std off (test_fusion). One inverter silent is not
/// stale: its inputs come from its axle partner (network_inputs(),
/// EstimatorConfig::gru_substitute_missing_wheel; counters: gru_wheel_substituted).

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <type_traits>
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

enum class OutputPolicy : std::uint8_t { kMkf, kGru, kGruWithFallback, kFused };

/// Every output policy, the default first: what --output and [estimator] output accept.
inline constexpr std::array<OutputPolicy, 4> kOutputPolicies{
    {OutputPolicy::kFused, OutputPolicy::kMkf, OutputPolicy::kGru, OutputPolicy::kGruWithFallback}};

[[nodiscard]] const char* policy_name(OutputPolicy p) noexcept;
[[nodiscard]] std::optional<OutputPolicy> parse_policy(const std::string& s) noexcept;
/// The policies' names joined by `sep` ("fused|mkf|gru|gru_with_mkf_fallback" for "|").
[[nodiscard]] std::string policy_names(const char* sep);

/// What became of the network's outputs in the fused estimate this cycle:
/// kNone (not the fused policy, or no network), kApplied (entered the MKF),
/// kGated (the chi-square gate rejected every fused state), kNotReady
/// (warming up, a non-finite input, or no variance head), kStaleInput (an
/// input older than gru_max_input_age_ns), kOutOfRange (an input outside its
/// training range; Estimate::gru_outside names it), kHighVariance (every
/// fused state's predicted std above its gru_max_std). The diagnostics frame
/// VELEST_DIAG_NETWORK sends it: one enum, generated from drivers/velest.dbc.
using NetworkUpdate = drivers::NetworkState;

struct EstimatorConfig {
  OutputPolicy policy{OutputPolicy::kFused};
  std::uint32_t gru_warmup_steps{200};
  estimation::TimeNs gru_max_input_age_ns{50'000'000};
  /// The same for a velocity sensor the network takes as an input (optical_*,
  /// gnss_*): GNSS reports at 20 Hz, so its held sample is up to 50 ms old
  /// plus its latency in normal running; stale after two samples missed.
  estimation::TimeNs gru_max_velocity_age_ns{120'000'000};
  /// While the MKF finds one IMU frozen (repeating identical readings) and the
  /// other healthy, the network's inputs of the frozen one get the healthy
  /// one's readings (a frozen IMU otherwise feeds it a constant it never saw).
  bool gru_substitute_frozen_imu{true};
  /// While exactly one wheel's inverter is silent (its held sample older than
  /// gru_max_input_age_ns, or never heard while the other three have been for
  /// longer than that: dead from power-on) and the other three are fresh, the network's inputs
  /// of that wheel come from its axle partner (network_inputs()) and count as
  /// fresh, so one dead inverter does not take the network out. Two or more
  /// silent: no substitute, the network is skipped as for any stale input.
  bool gru_substitute_missing_wheel{true};
  /// While a wheel's inputs are its axle partner's, the network's predicted
  /// std (every output: what the gate, the fused update and the published std
  /// use) is multiplied by this: the variance head was trained on real inputs
  /// and does not know that one is a substitute. 2 was chosen on three tuning
  /// drives (tools/eval/README.md, seeds 9601-9603, one inverter silent 6 s):
  /// in the outage, factor 1 / 2 / 3 / 4: 686 / 418 / 155 / 34 valid vx, vy
  /// steps more than 3 std off, while the outage's steps with a valid vx fell
  /// to 96 / 76 / 45 / 35 % (the network's std above vx's validity bound).
  double gru_substituted_std_factor{2.0};
  /// A network whose weights file says it was trained on the drives' left-right mirror images too
  /// (nn::kWeightsFlagMirror, train.py --augment-mirror) also runs, on a second hidden state, on the
  /// mirror image of its inputs (nn::mirrored(): lateral signals negated, left and right swapped), and
  /// its output is the mean of the two, the mirror image's mirrored back: a two-member ensemble at no
  /// cost in training. The predicted variance is the two Gaussians' mixture's, the mean of their
  /// variances plus (a - b)^2 / 4 (a, b: the two estimates), so where the two disagree the network says
  /// it is less sure. On the 24 held-out drives the network alone (--output gru) goes from vx 0.106 / vy
  /// 0.068 to 0.097 / 0.065 m/s (tools/eval/README.md, "The mirror image as a second opinion"). Costs
  /// a second network step per cycle. A network without the flag runs once, as before.
  bool gru_mirror_average{true};
  /// kFused: the network outputs that enter the MKF (Output order). Default
  /// vx and vy only: the network's yaw rate and accelerations are, to within
  /// a few percent, a filtered copy of the IMU readings the MKF already
  /// updates on; fusing them would count the same IMU samples twice.
  std::array<bool, nn::kOutputCount> fused_outputs{true, true, false, false, false};
  /// kFused: the states (Output order) sent with the network's own std whenever its value went into them,
  /// covariance intersection's bound for the better of two estimates, instead of the larger of it and the
  /// filter's posterior. Default vx: with the network's vx noise inflated fused_variance_inflation times, the
  /// posterior is wider than fused vx's error where it is small (tools/eval/README.md, "The fused std's
  /// calibration": 82 % of the test drives' errors within 1 std, 76 % with this), while the network's vx std
  /// holds on cars unlike the car file's too; its vy std does not (62 % / 88 % within 1 / 2 std on the
  /// randomised tuning drives), and vy keeps the larger of the two.
  std::array<bool, nn::kOutputCount> fused_std_network{true, false, false, false, false};
  /// kFused: the network's predicted variance is multiplied by this (per
  /// output, Output order) before it enters the MKF. The network's error is strongly correlated from one step
  /// to the next (a slow drift, seconds long), while the filter takes each
  /// update as independent: 200 updates a second would shrink its covariance
  /// far below the network's own error. The factor counts roughly one
  /// correlation time's worth of updates as one independent measurement; its
  /// value was chosen on the tuning drives (tools/train/README.md: vx 4.5 with
  /// the stop-30 calibration, on randomised cars too, the largest whose fused std
  /// still covered at most 75 % of their errors within 1 std; vy 4.07, already there;
  /// stop 31: vx 6.5, the same measurement noise with the vx head calibrated on the
  /// car file's car alone, whose variance is 1 / 1.445 of stop 30's).
  std::array<double, nn::kOutputCount> fused_variance_inflation{6.5, 4.07, 5.0, 5.0, 5.0};
  /// kFused: the gate tests each fused output against the filter's state with
  /// the network's own (not inflated) variance; after this many network steps
  /// in a row that it rejected a state, the next one is passed to the filter
  /// (0: never). Off by default: on the tuning drives it changed nothing,
  /// while with the paper MKF a network 4 m/s off in vx captured the filter
  /// through it (fused vx RMSE 1.56 m/s on the sample drive, 0.22 without).
  std::uint32_t fused_reacquire_after{0};
  /// kFused: the gate takes the network's std as at most this (Output order): a network cannot widen
  /// the gate by predicting a large variance. Its 200 Hz outputs are not independent, so a gate wide
  /// enough for one step accepts a bias at every step and the filter follows it: on the launch of the
  /// sample drive the RNN-1's vx std rose to 0.5-1.2 m/s, the gate to 5.6 m/s, and a network 4 m/s off
  /// captured the fused vx on 3 of 6 sensor seeds (test_fusion). 0.5 m/s is the RNN-1's vx std's 96th
  /// percentile on the test and validation drives (vy's never passes 0.15).
  std::array<double, nn::kOutputCount> fused_gate_max_std{0.5, 0.5, 0.2, 2.0, 2.0};
  /// Fallback: a fused output whose predicted std exceeds this bound (Output
  /// order, the outputs' units) is not fused that step (the others still are).
  std::array<double, nn::kOutputCount> gru_max_std{2.0, 1.0, 0.2, 2.0, 2.0};
  /// kFused: a state enters only while the filter's own std of it is at most
  /// this (Output order): a filter that does not know the state yet cannot
  /// gate the network (the first update would set it, and the gate would
  /// accept whatever followed: a network 6 m/s off in vy captured the filter
  /// at standstill, where the MKF's vy std is 16 m/s).
  std::array<double, nn::kOutputCount> fused_filter_max_std{1.0, 1.0, 0.2, 2.0, 2.0};
  /// Fallback: an input outside [min - m, max + m] of its training range
  /// (m = margin x the range, the weights file records the range) stops the
  /// network's update; negative: no range check.
  float gru_input_range_margin{0.1F};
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
  /// The network's predicted 1-sigma (NaN: no variance head, or not estimated).
  std::array<double, nn::kOutputCount> gru_std{};
  /// The relative std of the speed's own scale (the wheels' mean radius, MkfEstimate::speed_scale_std), which
  /// std_dev's vx and vy carry, whatever the source: std_dev = sqrt(source's std^2 + (this * value)^2).
  double speed_scale_std{0.0};
  bool gru_ran{false};                          ///< the network stepped this cycle
  bool gru_usable{false};                       ///< warmed up and every input fresh
  NetworkUpdate network{NetworkUpdate::kNone};  ///< kFused: what became of the network's outputs
  /// kFused: the states whose network value entered the filter at the last network step (their std is at
  /// least the network's own).
  std::array<bool, nn::kOutputCount> fused_into{};
  /// kOutOfRange: the first input outside its training range.
  nn::Signal gru_outside{nn::Signal::imu1_ax};
};

struct EstimatorCounters {
  std::uint64_t steps{0};
  std::uint64_t gru_steps{0};
  std::uint64_t gru_refused_input{0};      ///< a network input was not finite: the network did not step
  std::uint64_t gru_stale_input{0};        ///< cycles with a network input older than the limit
  std::uint64_t gru_recovering{0};         ///< fresh cycles still counted stale: the state forgets a held input
  std::uint64_t fallback_to_mkf{0};        ///< kGruWithFallback cycles that sent the MKF
  std::uint64_t gru_imu_substituted{0};    ///< network steps with a frozen IMU's inputs from the other IMU
  std::uint64_t gru_wheel_substituted{0};  ///< network steps with a silent wheel's inputs from its axle partner
  std::uint64_t resets{0};                 ///< reset() calls (log gaps, clock jumps)
  // kFused, per network step: what became of its outputs
  std::uint64_t fused_applied{0};              ///< entered the MKF (at least one fused state)
  std::uint64_t fused_gated{0};                ///< every fused state rejected by the chi-square gate
  std::uint64_t fused_state_gated{0};          ///< steps with at least one fused state rejected by the gate
  std::uint64_t fused_state_high_variance{0};  ///< steps with at least one fused state's std above its bound
  std::uint64_t fused_state_unverifiable{0};   ///< steps with a fused state left out: the filter's std above its bound
  std::uint64_t fused_reacquired{0};           ///< a state let through after fused_reacquire_after rejections in a row
  std::uint64_t fused_not_ready{0};            ///< warming up, non-finite input, or no variance head
  std::uint64_t fused_stale_input{0};          ///< skipped: an input older than the limit
  std::uint64_t fused_out_of_range{0};         ///< skipped: an input outside its training range
  std::uint64_t fused_high_variance{0};        ///< skipped: every fused state's predicted std above its bound
};

/// The paper's shapes with room for every signal velest decodes (nn::kSignalCount:
/// the velocity sensors beside the paper's 13), for a model on more than 13
/// inputs. Separate types, so that a model on up to 13 inputs keeps the
/// 13-input networks' cost (a step's input matvec scales with the capacity).
using Rnn1AllSignals = nn::GruNetwork<nn::kSignalCount, nn::Rnn1::kMaxOut, 64>;
using Rnn2AllSignals = nn::GruNetwork<nn::kSignalCount, nn::Rnn2::kMaxOut, 32, 32>;
using FixedRnn1AllSignals = nn::FixedGruNetwork<nn::kSignalCount, nn::FixedRnn1::kMaxOut, 64>;
using FixedRnn2AllSignals = nn::FixedGruNetwork<nn::kSignalCount, nn::FixedRnn2::kMaxOut, 32, 32>;

/// The networks this build can run (shapes are compile-time, see nn/gru.hpp
/// and nn/gru_fixed.hpp): float or fixed point (int16 weights and
/// activations, int32 accumulation), one layer of 64 or two of 32, on up to
/// 13 inputs or (the *AllSignals) on any subset of the signals. load_gru
/// takes the first that accepts the file, the 13-input ones first.
using GruModel = std::variant<std::monostate, nn::Rnn1, nn::Rnn2, nn::FixedRnn1, nn::FixedRnn2, Rnn1AllSignals,
                              Rnn2AllSignals, FixedRnn1AllSignals, FixedRnn2AllSignals>;

/// f(net) for the network `model` holds, or `none` when it holds none (std::monostate): the one place that
/// tells the two apart.
template <class Model, class R, class F>
[[nodiscard]] VELEST_RT R with_network(Model& model, R none, F&& f) noexcept {
  return std::visit(
      [&none, &f](auto& net) -> R {
        if constexpr (std::is_same_v<std::decay_t<decltype(net)>, std::monostate>) {
          return none;
        } else {
          return f(net);
        }
      },
      model);
}
/// As above, for an f that returns nothing.
template <class Model, class F>
VELEST_RT void with_network(Model& model, F&& f) noexcept {
  (void)with_network(model, false, [&f](auto& net) {
    f(net);
    return true;
  });
}

enum class GruPrecision : std::uint8_t { kFloat, kFixed };

/// Cycles of a `loop_rate_hz` loop per step of a network trained at
/// `model_rate_hz` (1 when equal, 2 for 100 Hz in 200 Hz), or 0 when the
/// loop rate is not a whole multiple of the model's (to 0.1%).
[[nodiscard]] std::uint32_t gru_decimation(float model_rate_hz, float loop_rate_hz) noexcept;

/// What network_inputs() substituted.
struct InputSubstitution {
  bool imu{false};  ///< a frozen IMU's inputs are the other IMU's
  int wheel{-1};    ///< the wheel (FL, FR, RL, RR) whose inputs came from its axle partner; -1: none
};

/// The network's inputs of one cycle, exactly as the estimator builds them
/// (velest-features writes the same for training): the signals of the ZOH
/// frame, then
/// - with `config.gru_substitute_frozen_imu`, while `mkf` (already stepped on
///   `f`) finds one IMU frozen and the other healthy, the frozen IMU's inputs
///   replaced by the healthy one's;
/// - with `config.gru_substitute_missing_wheel`, while exactly one wheel's
///   held sample is older than `config.gru_max_input_age_ns` (its inverter
///   silent) and the other three are fresh, that wheel's
///   inputs from its axle partner (FL<->FR, RL<->RR), moved across the axle
///   by rigid-body kinematics: the wheel's ground speed along its heading
///   differs from the partner's by -r (y_w - y_p) cos(delta) (r the yaw rate,
///   the mean of the fresh IMUs' yaw-rate inputs; delta the steering input
///   for a front wheel, 0 at the rear; y the wheels' positions from the car
///   file's [vehicle]), so
///     omega_w = (omega_p R_p - r (y_w - y_p) cos(delta)) / R_w,
///   which carries the partner's slip speed over unchanged (the two wheels
///   of an axle see close to the same slip under similar torque), and the
///   torque is the partner's (the same motor and gearing; it differs by what
///   torque vectoring adds in a corner). It uses only the network's own
///   inputs and the geometry, never the filter's state: the app's fused MKF
///   (the network in it) and velest-features' MKF (no network) give the same
///   substitute, and the network cannot feed its own error back through it.
///   No substitute without a fresh IMU, or for a front wheel without a fresh
///   steering angle. A wheel never heard (since start or reset()) counts as
///   silent once each of the other three has been heard for longer than
///   `config.gru_max_input_age_ns` (their first samples' Held::first_t_ns):
///   the same time a heard wheel may go without a frame, measured from when
///   the bus came up rather than from the grid's start (which differs between
///   the app and velest-features), so an inverter dead from power-on gets the
///   substitute ~50 ms into the drive, while one merely late (the inverters'
///   first frames come in any order) has it only until its first frame,
///   which is fresh from the cycle it arrives: from then on its own readings,
///   as when a silent inverter comes back.
[[nodiscard]] VELEST_RT InputSubstitution network_inputs(const estimation::ZohFrame& f,
                                                         const estimation::MixedKalmanFilter& mkf,
                                                         const EstimatorConfig& config, nn::SignalFrame& out) noexcept;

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
  /// Every network input younger than its limit; `substituted_wheel` (0-3, or
  /// -1) is exempt: its inputs are its axle partner's, which are fresh.
  VELEST_RT bool gru_inputs_fresh(const estimation::ZohFrame& f, int substituted_wheel) const noexcept;
  /// The network's hidden state to zero (no network: nothing).
  VELEST_RT void reset_network() noexcept;

  EstimatorConfig config_;
  SensorFrontend frontend_;
  estimation::ZeroOrderHold zoh_;
  estimation::MixedKalmanFilter mkf_;
  GruModel& model_;
  nn::SignalFrame signals_{};
  VELEST_RT NetworkUpdate fuse_network(bool fresh) noexcept;

  std::array<float, nn::kOutputCount> gru_out_{};
  std::array<float, nn::kOutputCount> gru_var_{};
  NetworkUpdate last_network_{NetworkUpdate::kNone};
  std::array<bool, nn::kOutputCount> fused_into_{};          ///< Estimate::fused_into of the last network step
  std::array<std::uint32_t, nn::kOutputCount> gated_run_{};  ///< per state: network steps in a row the gate rejected
  std::uint32_t gru_valid_steps_{0};
  std::uint32_t gru_stale_run_{0};                ///< network steps in a row with a stale input (at most the warm-up)
  std::uint32_t gru_recovering_{0};               ///< fresh steps still to go before the network counts as fresh again
  bool gru_wheel_substituted_{false};             ///< the last network step had a wheel's inputs from its partner
  std::uint32_t gru_decimation_{1};               ///< loop cycles per network step
  bool gru_mirror_{false};                        ///< gru_mirror_average and the network was trained on mirror images
  std::array<bool, nn::kOutputCount> gru_has_{};  ///< the states the network estimates
  std::uint64_t cycle_{0};
  EstimatorCounters counters_{};
  Estimate out_{};
};

}  // namespace velest::app
