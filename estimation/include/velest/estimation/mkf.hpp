#pragma once
/// @file
/// The Mixed Kalman Filter of Srinivasan et al. (RA-L 2020), section III-B:
/// EKF propagation of x = [vx, vy, r, ax, ay], linear KF updates for both
/// IMUs' yaw rate and accelerations (lever arms compensated), and one UKF
/// update for the combined wheel velocity (the wheel with the smallest |SR(T)|,
/// moved to the CoG). In reference mode, linear updates of the optical and
/// GNSS velocity sensors are added.
///
/// `[mkf] model` (MkfConfig::model) picks the vehicle model: kPaper is the paper's filter bit for bit;
/// kSingleTrack (the default) measures only the speed along each wheel's heading and ties vy and the yaw
/// rate to the IMUs' lateral and yaw accelerations through the tyres' lateral forces (tyre_model.hpp),
/// and bounds the states through sensor outages (an explicit hold without IMUs, vx within what the
/// accelerations allow since the last wheel update); it also carries the surface grip as a sixth state,
/// which scales both tyre maps (MkfTyreConfig::grip_init). The paper's filter keeps it at 1 and runs on
/// the other five, bit for bit as before.
///
/// Usage, once per 5 ms grid instant:
///   const ZohFrame& f = zoh.tick(t);   // after pushing the samples received
///   mkf.step(f);
///   const MkfEstimate& e = mkf.estimate();
///
/// Robustness: standstill bias calibration at start-up; per-sensor staleness
/// (age of the held sample) and freeze detection (an IMU repeating identical
/// values); chi-square innovation gating; NaN/Inf inputs never reach the
/// state; the covariance is kept symmetric with a bounded diagonal, and a
/// non-finite state resets the filter (counted). Storage is fixed-size; step()
/// does not allocate.

#include <array>
#include <cmath>
#include <cstdint>

#include "velest/estimation/kalman.hpp"
#include "velest/estimation/mkf_config.hpp"
#include "velest/estimation/mkf_model.hpp"
#include "velest/estimation/steering_offset.hpp"
#include "velest/estimation/vehicle.hpp"
#include "velest/estimation/wheel_radius.hpp"
#include "velest/estimation/zoh.hpp"
#include "velest/platform/realtime.hpp"

namespace velest::estimation {

/// The filter's measurement updates, for statistics and NIS.
enum class MkfUpdate : std::uint8_t {
  kImu1Yaw = 0,
  kImu2Yaw,
  kImu1Accel,
  kImu2Accel,
  kWheel,
  kOptical,
  kGnss,
  kStandstill,
  kTyre,     ///< single-track model: lateral-force and yaw-moment balance (pseudo-measurement)
  kVyPrior,  ///< single-track model: weak vy ~ N(0, .) prior
  kNetwork,  ///< an outside estimate of the states (the network's outputs): update_observation()
  kCount
};
inline constexpr std::size_t kNumMkfUpdates = static_cast<std::size_t>(MkfUpdate::kCount);

/// Dimension of each update's measurement (for NIS consistency checks).
[[nodiscard]] constexpr int measurement_dim(MkfUpdate u) noexcept {
  switch (u) {
    case MkfUpdate::kImu1Yaw:
    case MkfUpdate::kImu2Yaw:
    case MkfUpdate::kVyPrior:
      return 1;
    case MkfUpdate::kNetwork:
      return 0;  // as many as the observation has
    case MkfUpdate::kStandstill:
      return 3;
    default:
      return 2;
  }
}

/// Sensors whose health the filter tracks.
enum class MkfSensor : std::uint8_t {
  kImu1 = 0,
  kImu2,
  kWheelFL,
  kWheelFR,
  kWheelRL,
  kWheelRR,
  kSteering,
  kOptical,
  kGnss,
  kCount
};
inline constexpr std::size_t kNumMkfSensors = static_cast<std::size_t>(MkfSensor::kCount);

enum class SensorHealth : std::uint8_t {
  kNever = 0,  ///< no sample yet
  kOk,
  kStale,   ///< held sample older than its staleness limit
  kFrozen,  ///< identical values repeated (IMUs; the steering angle while the car turns, MkfConfig)
};

struct UpdateStats {
  std::uint64_t applied{0};
  std::uint64_t gated{0};
  std::uint64_t singular{0};
  std::uint64_t skipped_unhealthy{0};  ///< sensor stale or frozen when a sample was due
};

struct MkfStats {
  std::array<UpdateStats, kNumMkfUpdates> update{};
  std::uint64_t steps{0};
  std::uint64_t time_gaps{0};  ///< steps whose dt exceeded max_dt_s (or went backwards)
  std::uint64_t resets{0};     ///< non-finite state/covariance: filter re-initialised
  std::uint64_t covariance_clamps{0};
  std::uint64_t wheel_none_usable{0};  ///< wheel update due but no wheel with a usable slip ratio
  std::uint64_t wheel_reacquired{0};
  std::uint64_t velocity_reacquired{0};
  std::uint64_t frozen_events{0};  ///< transitions into kFrozen
  std::uint64_t stale_events{0};   ///< transitions into kStale
  std::uint64_t outage_clamps{0};  ///< steps whose vx was held within the outage bound (kSingleTrack)
  std::uint64_t holds{0};          ///< steps propagated as a hold: no IMU healthy (kSingleTrack)
};

/// What the filter did in the last step (for logging and NIS/NEES evaluation).
struct MkfStepInfo {
  std::array<bool, kNumMkfUpdates> applied{};
  std::array<bool, kNumMkfUpdates> attempted{};
  std::array<double, kNumMkfUpdates> nis{};
  int wheel_used{-1};                           ///< index of the wheel used by the UKF update, -1: none
  std::array<double, kNumWheels> slip_ratio{};  ///< SR(T) of the wheel used (NaN for the others, and unknown)
  Vec<2> wheel_velocity_cog{Vec<2>::Zero()};    ///< the combined wheel velocity moved to the CoG (m/s)
};

/// An outside estimate of some of the states (the network's outputs), each with its variance.
struct StateObservation {
  std::array<double, kOutputDim> value{};     ///< vx, vy, r, ax, ay (state order)
  std::array<double, kOutputDim> variance{};  ///< > 0 and finite: observed; otherwise not observed
};

/// Calibrated sensor biases (raw reading minus true value).
struct ImuBias {
  double ax_m_s2{0.0};
  double ay_m_s2{0.0};
  double yaw_rate_rad_s{0.0};
  bool calibrated{false};
};

enum class CalibrationState : std::uint8_t {
  kWaiting = 0,  ///< collecting standstill samples
  kDone,         ///< biases estimated (for each IMU with enough samples)
  kSkipped,      ///< disabled in the configuration
};

struct MkfEstimate {
  TimeNs t_ns{0};
  double vx_m_s{0.0};
  double vy_m_s{0.0};
  double yaw_rate_rad_s{0.0};
  double ax_m_s2{0.0};
  double ay_m_s2{0.0};
  std::array<double, kOutputDim> std_dev{};  ///< sqrt of the covariance diagonal, same order
  /// Per state: the filter is initialised, the sensors the state depends on are alive, and its standard
  /// deviation is below MkfValidity::max_std (r, ax, ay: an IMU; vx: an IMU and a wheel speed; vy: also
  /// the steering angle).
  std::array<bool, kOutputDim> valid{};
  double grip{1.0};  ///< surface grip relative to the car file's tyres (kSingleTrack; 1 for kPaper)
  /// The relative std of the speed's own scale, which the wheels' radii leave and no update observes
  /// (WheelRadiusEstimate::speed_scale_std; 0 while a velocity sensor is healthy in reference mode). Not in
  /// std_dev: it is common to every wheel-speed estimate (the network's too), so it cannot weigh one
  /// against the other; whoever reports a velocity adds it (app::Estimator: std^2 + (k v)^2).
  double speed_scale_std{0.0};
  /// Each wheel's rolling radius in use (m): the car file's, divided by its learnt reading scale (kSingleTrack)
  std::array<double, kNumWheels> wheel_radius_m{};
  /// The steering offset subtracted from the measured angle (rad; SteeringOffsetEstimate, 0 while not learnt)
  double steering_offset_rad{0.0};
  bool initialised{false};
  CalibrationState calibration{CalibrationState::kWaiting};
};

class MixedKalmanFilter {
 public:
  MixedKalmanFilter(const MkfConfig& config, const VehicleGeometry& geometry) noexcept;

  /// Advances the filter to the frame's grid instant and applies every update that has a fresh, healthy sample.
  VELEST_RT void step(const ZohFrame& frame) noexcept;

  /// Linear KF update with an outside estimate of some states (H selects the observed ones), gated by the
  /// chi-square test at probability 0.999 for their number; call after step() in the same cycle. Counted in
  /// stats().update[kNetwork]; the estimate is published again. No state observed: kSingular, not counted.
  VELEST_RT UpdateResult update_observation(const StateObservation& o) noexcept;

  /// Back to the state after construction (calibration starts again).
  void reset() noexcept;

  [[nodiscard]] const MkfEstimate& estimate() const noexcept { return est_; }
  [[nodiscard]] const State& state() const noexcept { return x_; }
  [[nodiscard]] const Covariance& covariance() const noexcept { return P_; }
  [[nodiscard]] const MkfStats& stats() const noexcept { return stats_; }
  [[nodiscard]] const MkfStepInfo& last_step() const noexcept { return info_; }
  [[nodiscard]] const WheelRadiusEstimate& wheel_radius() const noexcept { return radius_est_; }
  [[nodiscard]] const SteeringOffsetEstimate& steering_offset() const noexcept { return steer_est_; }
  [[nodiscard]] SensorHealth health(MkfSensor s) const noexcept { return health_[static_cast<std::size_t>(s)]; }
  [[nodiscard]] const ImuBias& bias(ImuId imu) const noexcept { return bias_[index(imu)]; }
  [[nodiscard]] const MkfConfig& config() const noexcept { return cfg_; }
  [[nodiscard]] const VehicleGeometry& geometry() const noexcept { return geo_; }

 private:
  VELEST_RT void init_state() noexcept;
  VELEST_RT void update_health(const ZohFrame& f) noexcept;
  /// The steering sensor's health with the freeze test (MkfConfig::steering_freeze_span_rad).
  VELEST_RT SensorHealth steering_health(const ZohFrame& f) noexcept;
  /// The freeze test's run of repeats and the span seen during it start over (no repeat, an empty span).
  VELEST_RT void restart_steering_freeze_test() noexcept;
  VELEST_RT void calibrate(const ZohFrame& f) noexcept;
  VELEST_RT void predict(double dt) noexcept;
  VELEST_RT void update_imu(const ZohFrame& f, std::size_t i) noexcept;
  VELEST_RT void update_wheels(const ZohFrame& f) noexcept;
  /// kSingleTrack: one sample of the wheels' relative radii where the driving allows (wheel_radius.hpp).
  VELEST_RT void learn_radii(const ZohFrame& f, double dt) noexcept;
  /// kSingleTrack, baseline mode: one sample of the steering offset where the driving allows (steering_offset.hpp).
  VELEST_RT void learn_steering_offset(const ZohFrame& f, double dt) noexcept;
  /// The road-wheel steering angle: the sensor's reading less the learnt offset.
  [[nodiscard]] double steering_rad(const ZohFrame& f) const noexcept {
    return f.steering.value.delta_rad - steer_est_.offset_rad();
  }
  VELEST_RT void update_wheel_heading(const ZohFrame& f, std::size_t w, double delta, double load) noexcept;
  VELEST_RT void update_tyres(const ZohFrame& f) noexcept;
  VELEST_RT void update_vy_prior(double dt) noexcept;
  /// The tyre maps on the grip state (clamped to [grip_min, grip_max]), when it has moved.
  VELEST_RT void follow_grip() noexcept;
  [[nodiscard]] double clamped_grip(double g) const noexcept {
    return std::fmin(std::fmax(g, cfg_.tyre.grip_min), cfg_.tyre.grip_max);
  }
  /// The SR map in use: the car file's (kPaper), or on the estimated surface (kSingleTrack).
  [[nodiscard]] const SlipMapConfig& slip() const noexcept {
    return cfg_.model == MkfModel::kSingleTrack ? slip_now_ : cfg_.slip;
  }
  VELEST_RT void bound_outage(TimeNs t) noexcept;
  VELEST_RT void update_velocity_sensor(const ZohFrame& f, std::size_t i) noexcept;
  VELEST_RT void update_standstill() noexcept;
  VELEST_RT void record(MkfUpdate u, const UpdateResult& r) noexcept;
  VELEST_RT void bound_covariance() noexcept;
  VELEST_RT void publish(TimeNs t) noexcept;
  [[nodiscard]] bool standstill(const ZohFrame& f) const noexcept;
  [[nodiscard]] bool healthy(MkfSensor s) const noexcept { return health(s) == SensorHealth::kOk; }
  [[nodiscard]] bool any_healthy_wheel() const noexcept {
    return healthy(MkfSensor::kWheelFL) || healthy(MkfSensor::kWheelFR) || healthy(MkfSensor::kWheelRL) ||
           healthy(MkfSensor::kWheelRR);
  }

  MkfConfig cfg_;
  VehicleGeometry geo_;
  State x_{State::Zero()};
  Covariance P_{Covariance::Identity()};
  TimeNs last_t_ns_{0};
  bool have_time_{false};
  bool have_wheel_{false};   // kSingleTrack: a wheel update has been applied (vx_wheel_, t_wheel_ns_)
  bool rdot_restart_{true};  // the next cycle with an IMU starts the yaw-acceleration differencing over
  double prev_r_{0.0};
  double rdot_{0.0};
  double r_delay_s_{0.0};  // how long ago the car had the yaw-rate state's value (its IMU samples' delay)
  // Outage bound (kSingleTrack): vx after the last applied wheel update, and when.
  double vx_wheel_{0.0};
  TimeNs t_wheel_ns_{0};
  // Surface grip (kSingleTrack): the grip the tyre maps are scaled to (the state's), and the maps.
  double grip_{1.0};
  SlipMapConfig slip_now_{};
  MkfTyreConfig tyre_now_{};
  // The wheels' rolling radii in use (the car file's over the learnt scales; the car file's for kPaper).
  WheelRadiusEstimate radius_est_;
  SteeringOffsetEstimate steer_est_;
  std::array<double, kNumWheels> radius_{};

  std::array<SensorHealth, kNumMkfSensors> health_{};
  std::array<ImuReading, kNumImus> last_imu_{};
  std::array<std::uint32_t, kNumImus> imu_repeats_{};
  // Steering freeze (MkfConfig::steering_freeze_span_rad): the last fresh angle, how often it repeated, and
  // the range of the angle the yaw rate asked for meanwhile.
  double last_steer_rad_{0.0};
  std::uint32_t steer_repeats_{0};
  double steer_kin_min_{0.0};
  double steer_kin_max_{0.0};
  // Adaptive IMU noise (kSingleTrack, imu_noise_adapt_s > 0): per IMU the estimated noise variance of
  // yaw rate, ax, ay, the last fresh sample of each, and when it was taken.
  std::array<std::array<double, 3>, kNumImus> imu_noise_var_{};
  std::array<std::array<double, 3>, kNumImus> imu_last_sample_{};
  std::array<TimeNs, kNumImus> imu_update_ns_{};
  std::uint32_t wheel_gated_run_{0};
  std::array<std::uint32_t, kNumVelocitySources> velocity_gated_run_{};

  CalibrationState cal_state_{CalibrationState::kWaiting};
  TimeNs cal_start_ns_{0};
  bool cal_started_{false};
  std::uint32_t cal_moving_run_{0};
  std::array<std::array<double, 3>, kNumImus> cal_sum_{};
  std::array<std::uint32_t, kNumImus> cal_n_{};
  std::array<ImuBias, kNumImus> bias_{};

  MkfStats stats_{};
  MkfStepInfo info_{};
  MkfEstimate est_{};
};

}  // namespace velest::estimation
