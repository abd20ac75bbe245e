#pragma once
/// @file
/// The signals the network can take as inputs and the states it can estimate:
/// the ONE list of their names and units. Everything else is derived from it:
/// - the C++ feature-file writer puts these names into every feature file's
///   header (feature_file.hpp), the weights file records the names the model
///   was trained on (weights.hpp), and the loader maps them back with
///   signal_from_name()/output_from_name();
/// - the Python side (tools/train/velest_formats.py) parses the two tables
///   below, between the BEGIN/END markers, out of this header; the smoke test
///   checks the parsed names against `velest-nn names`, which prints them from
///   this file.
///
/// Units are SI: m/s^2, rad/s, N m, rad, m/s (wheel speeds are wheel angular
/// speeds from the motor encoders, rad/s). Vehicle frame: x forward, y left,
/// z up (ISO 8855); positive yaw rate turns left.
///
/// The velocity sensors (optical_*, gnss_*: OPTICAL_VELOCITY and
/// GNSS_VELOCITY of velest.dbc, the ground velocity at the sensor's mounting
/// point, not moved to the CG) are signals like the others: a car that has one
/// may train a network on it. The paper's networks do not (kPaperFeatures),
/// and more than 13 inputs run in the app's wider networks (app::GruModel).
///
/// The paper's 13 inputs (3 per IMU, 2 torques, 4 wheel speeds, steering):
/// the two torques are the REAR pair (torque_rl, torque_rr). Reasons: under
/// acceleration the load moves to the rear axle, which takes the larger share
/// of the drive torque and shows the largest slip at launch (the paper's 20%
/// launch slip); the 10 degrees of sideslip the paper studies is at the rear
/// axle; and the left/right difference of the rear pair carries the
/// torque-vectoring yaw moment. A team with four motors can use
/// kAllSignals (all four torques) instead: the feature list is data in the
/// weights file, not a compile-time choice.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>

namespace velest::nn {

/// Index of a signal in a SignalFrame. The numeric values are not stored in
/// any file (files store names), so the order may change; names may not.
enum class Signal : std::uint8_t {
  imu1_ax,
  imu1_ay,
  imu1_yaw_rate,
  imu2_ax,
  imu2_ay,
  imu2_yaw_rate,
  torque_fl,
  torque_fr,
  torque_rl,
  torque_rr,
  wheel_speed_fl,
  wheel_speed_fr,
  wheel_speed_rl,
  wheel_speed_rr,
  steering_angle,
  optical_vx,
  optical_vy,
  gnss_vx,
  gnss_vy,
};
inline constexpr std::size_t kSignalCount = 19;

/// States the network can estimate.
enum class Output : std::uint8_t { vx, vy, yaw_rate, ax, ay };
inline constexpr std::size_t kOutputCount = 5;

struct SignalInfo {
  Signal signal;
  std::string_view name;
  std::string_view unit;
};

struct OutputInfo {
  Output output;
  std::string_view name;
  std::string_view unit;
};

// clang-format off
// BEGIN velest signal table (parsed by tools/train/velest_formats.py: one {Signal::x, "name", "unit"} per line)
inline constexpr std::array<SignalInfo, kSignalCount> kSignals{{
    {Signal::imu1_ax,        "imu1_ax",        "m/s^2"},
    {Signal::imu1_ay,        "imu1_ay",        "m/s^2"},
    {Signal::imu1_yaw_rate,  "imu1_yaw_rate",  "rad/s"},
    {Signal::imu2_ax,        "imu2_ax",        "m/s^2"},
    {Signal::imu2_ay,        "imu2_ay",        "m/s^2"},
    {Signal::imu2_yaw_rate,  "imu2_yaw_rate",  "rad/s"},
    {Signal::torque_fl,      "torque_fl",      "N m"},
    {Signal::torque_fr,      "torque_fr",      "N m"},
    {Signal::torque_rl,      "torque_rl",      "N m"},
    {Signal::torque_rr,      "torque_rr",      "N m"},
    {Signal::wheel_speed_fl, "wheel_speed_fl", "rad/s"},
    {Signal::wheel_speed_fr, "wheel_speed_fr", "rad/s"},
    {Signal::wheel_speed_rl, "wheel_speed_rl", "rad/s"},
    {Signal::wheel_speed_rr, "wheel_speed_rr", "rad/s"},
    {Signal::steering_angle, "steering_angle", "rad"},
    {Signal::optical_vx,     "optical_vx",     "m/s"},
    {Signal::optical_vy,     "optical_vy",     "m/s"},
    {Signal::gnss_vx,        "gnss_vx",        "m/s"},
    {Signal::gnss_vy,        "gnss_vy",        "m/s"},
}};
// END velest signal table

// BEGIN velest output table
inline constexpr std::array<OutputInfo, kOutputCount> kOutputs{{
    {Output::vx,       "vx",       "m/s"},
    {Output::vy,       "vy",       "m/s"},
    {Output::yaw_rate, "yaw_rate", "rad/s"},
    {Output::ax,       "ax",       "m/s^2"},
    {Output::ay,       "ay",       "m/s^2"},
}};
// END velest output table

// BEGIN velest mirror image (parsed by tools/train/velest_formats.py: the signals and outputs negated, then the pairs swapped)
// The left-right mirror image of a drive is a drive too: the car (symmetric but for its IMUs' mounting and
// its sensors' biases, whose mirror images are as plausible) driven through the mirrored track. Lateral
// signals and states change sign, left and right swap, everything else stays. Training takes it as
// augmentation (train.py --augment-mirror), the app as a second opinion of a network trained on it
// (mirrored(); app::EstimatorConfig::gru_mirror_average).
inline constexpr std::array<Signal, 7> kMirrorNegatedSignals{{
    Signal::imu1_ay, Signal::imu1_yaw_rate, Signal::imu2_ay, Signal::imu2_yaw_rate,
    Signal::steering_angle, Signal::optical_vy, Signal::gnss_vy,
}};
inline constexpr std::array<Output, 3> kMirrorNegatedOutputs{{Output::vy, Output::yaw_rate, Output::ay}};
inline constexpr std::array<std::array<Signal, 2>, 4> kMirrorSwappedSignals{{
    {Signal::torque_fl, Signal::torque_fr}, {Signal::torque_rl, Signal::torque_rr},
    {Signal::wheel_speed_fl, Signal::wheel_speed_fr}, {Signal::wheel_speed_rl, Signal::wheel_speed_rr},
}};
// END velest mirror image

// BEGIN velest paper features
inline constexpr std::array<Signal, 13> kPaperFeatures{{
    Signal::imu1_ax, Signal::imu1_ay, Signal::imu1_yaw_rate,
    Signal::imu2_ax, Signal::imu2_ay, Signal::imu2_yaw_rate,
    Signal::torque_rl, Signal::torque_rr,
    Signal::wheel_speed_fl, Signal::wheel_speed_fr, Signal::wheel_speed_rl, Signal::wheel_speed_rr,
    Signal::steering_angle,
}};
// END velest paper features
// clang-format on

/// The per-wheel and per-IMU signals, indexed like velest's per-sensor arrays:
/// wheels FL, FR, RL, RR (estimation::Wheel), IMUs 1, 2 (estimation::ImuId),
/// each IMU's ax, ay, yaw rate. The app's frontend fills a SignalFrame through
/// these and its substitutions (estimator.cpp) read and write through them.
inline constexpr std::array<Signal, 4> kWheelSpeedSignals{Signal::wheel_speed_fl, Signal::wheel_speed_fr,
                                                          Signal::wheel_speed_rl, Signal::wheel_speed_rr};
inline constexpr std::array<Signal, 4> kWheelTorqueSignals{Signal::torque_fl, Signal::torque_fr, Signal::torque_rl,
                                                           Signal::torque_rr};
inline constexpr std::array<std::array<Signal, 3>, 2> kImuSignals{
    {{Signal::imu1_ax, Signal::imu1_ay, Signal::imu1_yaw_rate},
     {Signal::imu2_ax, Signal::imu2_ay, Signal::imu2_yaw_rate}}};
/// Where ax, ay and the yaw rate are in each row of kImuSignals.
inline constexpr std::size_t kImuAx = 0;
inline constexpr std::size_t kImuAy = 1;
inline constexpr std::size_t kImuYawRate = 2;

/// All signals, in SignalFrame order (e.g. all four torques).
inline constexpr std::array<Signal, kSignalCount> kAllSignals = [] {
  std::array<Signal, kSignalCount> a{};
  for (std::size_t i = 0; i < kSignalCount; ++i) {
    a[i] = kSignals[i].signal;
  }
  return a;
}();

/// Prefixes of the target columns in a feature file: "target.vx" (the
/// reference pipeline's smoothed MKF) and "truth.vx" (simulator ground truth).
inline constexpr std::string_view kTargetPrefix = "target.";
inline constexpr std::string_view kTruthPrefix = "truth.";

[[nodiscard]] constexpr std::size_t index(Signal s) noexcept { return static_cast<std::size_t>(s); }
[[nodiscard]] constexpr std::size_t index(Output o) noexcept { return static_cast<std::size_t>(o); }
[[nodiscard]] constexpr std::string_view name(Signal s) noexcept { return kSignals[index(s)].name; }
[[nodiscard]] constexpr std::string_view name(Output o) noexcept { return kOutputs[index(o)].name; }
[[nodiscard]] constexpr std::string_view unit(Signal s) noexcept { return kSignals[index(s)].unit; }
[[nodiscard]] constexpr std::string_view unit(Output o) noexcept { return kOutputs[index(o)].unit; }

/// A velocity sensor's signal (optical_*, gnss_*), as opposed to the car's own sensors.
[[nodiscard]] constexpr bool is_velocity_sensor(Signal s) noexcept {
  return s == Signal::optical_vx || s == Signal::optical_vy || s == Signal::gnss_vx || s == Signal::gnss_vy;
}

[[nodiscard]] constexpr std::optional<Signal> signal_from_name(std::string_view n) noexcept {
  for (const auto& s : kSignals) {
    if (s.name == n) {
      return s.signal;
    }
  }
  return std::nullopt;
}

[[nodiscard]] constexpr std::optional<Output> output_from_name(std::string_view n) noexcept {
  for (const auto& o : kOutputs) {
    if (o.name == n) {
      return o.output;
    }
  }
  return std::nullopt;
}

// The tables are indexed by the enums: check that they agree.
static_assert([] {
  for (std::size_t i = 0; i < kSignalCount; ++i) {
    if (index(kSignals[i].signal) != i) {
      return false;
    }
  }
  for (std::size_t i = 0; i < kOutputCount; ++i) {
    if (index(kOutputs[i].output) != i) {
      return false;
    }
  }
  return true;
}());

/// The set of signals an application can build at run time (a bit per Signal).
class SignalSet {
 public:
  constexpr SignalSet() noexcept = default;
  [[nodiscard]] static constexpr SignalSet all() noexcept {
    SignalSet s;
    s.bits_ = (1U << kSignalCount) - 1U;
    return s;
  }
  constexpr SignalSet& insert(Signal s) noexcept {
    bits_ |= 1U << index(s);
    return *this;
  }
  constexpr SignalSet& erase(Signal s) noexcept {
    bits_ &= ~(1U << index(s));
    return *this;
  }
  [[nodiscard]] constexpr bool contains(Signal s) const noexcept { return (bits_ >> index(s)) & 1U; }

 private:
  std::uint32_t bits_ = 0;
};
static_assert(kSignalCount <= 32);

/// A signal's counterpart in the mirror image (kMirrorSwappedSignals; itself if it has none) and the sign
/// it takes there: mirrored[s] = mirror_sign(s) * frame[mirror_partner(s)].
[[nodiscard]] constexpr Signal mirror_partner(Signal s) noexcept {
  for (const auto& pair : kMirrorSwappedSignals) {
    if (pair[0] == s) {
      return pair[1];
    }
    if (pair[1] == s) {
      return pair[0];
    }
  }
  return s;
}
[[nodiscard]] constexpr float mirror_sign(Signal s) noexcept {
  for (const Signal n : kMirrorNegatedSignals) {
    if (n == s) {
      return -1.0F;
    }
  }
  return 1.0F;
}
/// An output's sign in the mirror image (no output has a partner).
[[nodiscard]] constexpr float mirror_sign(Output o) noexcept {
  for (const Output n : kMirrorNegatedOutputs) {
    if (n == o) {
      return -1.0F;
    }
  }
  return 1.0F;
}
// The mirror image of the mirror image is the drive itself, and a pair's two signals share a sign.
static_assert([] {
  for (const auto& s : kSignals) {
    if (mirror_partner(mirror_partner(s.signal)) != s.signal ||
        mirror_sign(mirror_partner(s.signal)) != mirror_sign(s.signal)) {
      return false;
    }
  }
  return true;
}());

/// Every known signal's latest value on the 200 Hz grid (after the
/// zero-order hold), indexed by Signal. The app fills one per step; the
/// network gathers the features its weights file names.
using SignalFrame = std::array<float, kSignalCount>;

/// The mirror image of a frame (the left-right mirrored drive's signals at the same instant).
[[nodiscard]] constexpr SignalFrame mirrored(const SignalFrame& f) noexcept {
  SignalFrame m{};
  for (std::size_t i = 0; i < kSignalCount; ++i) {
    const Signal s = kSignals[i].signal;
    m[i] = mirror_sign(s) * f[index(mirror_partner(s))];
  }
  return m;
}

}  // namespace velest::nn
