#include "velest/estimation/mkf.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

#include "velest/estimation/tyre_model.hpp"

namespace velest::estimation {
namespace {

constexpr double kNsToS = 1e-9;
// The yaw rate goes out moved forward by its delay up to this (s): fresh samples are a few ms old, and
// extrapolating with the yaw-acceleration estimate much further (no IMU for a while) would add more
// error than it removes.
constexpr double kMaxImuDelayS = 0.02;
// The grip state's initial standard deviation (around MkfTyreConfig::grip_init) and its largest variance.
constexpr double kGripInitStd = 0.3;
constexpr double kGripMaxVariance = 1.0;

constexpr std::size_t sensor_index(MkfSensor s) noexcept { return static_cast<std::size_t>(s); }
constexpr std::size_t update_index(MkfUpdate u) noexcept { return static_cast<std::size_t>(u); }

constexpr MkfSensor imu_sensor(std::size_t i) noexcept { return i == 0 ? MkfSensor::kImu1 : MkfSensor::kImu2; }
constexpr MkfSensor wheel_sensor(std::size_t i) noexcept {
  return static_cast<MkfSensor>(static_cast<std::size_t>(MkfSensor::kWheelFL) + i);
}
constexpr MkfSensor velocity_sensor(std::size_t i) noexcept { return i == 0 ? MkfSensor::kOptical : MkfSensor::kGnss; }

/// SR(T) with the force ratio clamped to the map's limit, for sigma points near the grip limit.
double slip_ratio_clamped(const SlipMapConfig& c, double torque_nm, double radius_m, double fz_n) noexcept {
  const double limit = c.max_force_ratio * c.mf_d * fz_n * radius_m;
  const double t = std::fmin(std::fmax(torque_nm, -limit), limit);
  return slip_ratio_from_torque(c, t, radius_m, fz_n);
}

/// Chi-square quantiles at probability 0.999 for 1 to 5 degrees of freedom.
constexpr std::array<double, kOutputDim> kChi2_999{{kChi2_999_1dof, kChi2_999_2dof, 16.266, 18.467, 20.515}};

/// The update of K of the states (indices idx[0..K)) by an observation of them, measurement noise diagonal.
template <int K>
UpdateResult observe_states(State& x, Covariance& P, const std::array<int, kOutputDim>& idx,
                            const StateObservation& o) noexcept {
  std::array<int, static_cast<std::size_t>(K)> states{};
  Vec<K> z;
  Mat<K, K> R = Mat<K, K>::Zero();
  for (int k = 0; k < K; ++k) {
    states[static_cast<std::size_t>(k)] = idx[static_cast<std::size_t>(k)];
    const auto i = static_cast<std::size_t>(idx[static_cast<std::size_t>(k)]);
    z(k) = o.value[i];
    R(k, k) = o.variance[i];
  }
  return kf_update_states<kStateDim, K>(x, P, states, z, R, kChi2_999[K - 1]);
}

/// a and b are the same double, bit for bit: a pure function gives the same result for both.
bool same_bits(double a, double b) noexcept {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

template <class T>
SensorHealth age_health(const Held<T>& h, TimeNs limit_ns) noexcept {
  if (!h.valid()) {
    return SensorHealth::kNever;
  }
  return h.age_ns > limit_ns ? SensorHealth::kStale : SensorHealth::kOk;
}

}  // namespace

GeometryError validate(const VehicleGeometry& g) noexcept {
  for (const Vec2& p : g.wheel_m) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) {
      return GeometryError::kNonFinite;
    }
  }
  for (const Vec2& p : g.imu_m) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) {
      return GeometryError::kNonFinite;
    }
  }
  for (const Vec2& p : g.velocity_sensor_m) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) {
      return GeometryError::kNonFinite;
    }
  }
  for (const double r : g.wheel_radius_m) {
    if (!std::isfinite(r)) {
      return GeometryError::kNonFinite;
    }
    if (!(r > 0.05 && r < 1.0)) {
      return GeometryError::kBadRadius;
    }
  }
  const auto& w = g.wheel_m;
  const bool corners =
      w[0].x > w[2].x && w[0].x > w[3].x && w[1].x > w[2].x && w[1].x > w[3].x && w[0].y > w[1].y && w[2].y > w[3].y;
  return corners ? GeometryError::kNone : GeometryError::kWheelsNotAtCorners;
}

MixedKalmanFilter::MixedKalmanFilter(const MkfConfig& config, const VehicleGeometry& geometry) noexcept
    : cfg_{config}, geo_{geometry}, radius_est_{config.wheel_radius}, steer_est_{config.steering_offset} {
  reset();
}

void MixedKalmanFilter::reset() noexcept {
  init_state();
  last_t_ns_ = 0;
  have_time_ = false;
  prev_r_ = 0.0;
  rdot_ = 0.0;
  r_delay_s_ = 0.0;
  rdot_restart_ = true;
  vx_wheel_ = 0.0;
  t_wheel_ns_ = 0;
  have_wheel_ = false;
  health_ = {};
  last_imu_ = {};
  imu_repeats_ = {};
  last_steer_rad_ = 0.0;
  restart_steering_freeze_test();
  imu_noise_var_ = {};
  imu_last_sample_ = {};
  imu_update_ns_ = {};
  wheel_gated_run_ = 0;
  velocity_gated_run_ = {};
  radius_est_.reset();
  steer_est_.reset();
  radius_ = geo_.wheel_radius_m;
  cal_state_ = cfg_.bias.enabled ? CalibrationState::kWaiting : CalibrationState::kSkipped;
  cal_start_ns_ = 0;
  cal_started_ = false;
  cal_moving_run_ = 0;
  cal_sum_ = {};
  cal_n_ = {};
  bias_ = {};
  stats_ = {};
  info_ = {};
  est_ = {};
  est_.calibration = cal_state_;
}

void MixedKalmanFilter::init_state() noexcept {
  x_.setZero();
  P_.setZero();
  const double v0 = cfg_.model == MkfModel::kSingleTrack ? cfg_.validity.init_vel_m_s : cfg_.init_vel_m_s;
  P_(kVx, kVx) = v0 * v0;
  P_(kVy, kVy) = P_(kVx, kVx);
  P_(kR, kR) = cfg_.init_yaw_rate_rad_s * cfg_.init_yaw_rate_rad_s;
  P_(kAx, kAx) = cfg_.init_accel_m_s2 * cfg_.init_accel_m_s2;
  P_(kAy, kAy) = P_(kAx, kAx);
  // The grip: the car file's value, known to +-0.3 (kSingleTrack); the paper's filter has none (1, exactly).
  const bool single_track = cfg_.model == MkfModel::kSingleTrack;
  x_(kGrip) = single_track ? cfg_.tyre.grip_init : 1.0;
  P_(kGrip, kGrip) = single_track ? kGripInitStd * kGripInitStd : 0.0;
  grip_ = std::numeric_limits<double>::quiet_NaN();  // the maps follow the state's grip at the next use
  follow_grip();
}

void MixedKalmanFilter::step(const ZohFrame& f) noexcept {
  info_ = MkfStepInfo{};
  info_.slip_ratio.fill(std::numeric_limits<double>::quiet_NaN());
  ++stats_.steps;
  update_health(f);

  double dt = 0.0;
  if (!have_time_) {
    have_time_ = true;
    last_t_ns_ = f.t_ns;
  } else {
    const TimeNs dt_ns = f.t_ns - last_t_ns_;
    if (dt_ns <= 0) {
      ++stats_.time_gaps;
    } else {
      last_t_ns_ = f.t_ns;
      dt = static_cast<double>(dt_ns) * kNsToS;
      if (dt > cfg_.max_dt_s) {
        ++stats_.time_gaps;
        dt = cfg_.max_dt_s;
      }
    }
  }
  const bool single_track = cfg_.model == MkfModel::kSingleTrack;
  const bool any_imu = healthy(MkfSensor::kImu1) || healthy(MkfSensor::kImu2);
  if (dt > 0.0) {
    if (single_track && !any_imu && cal_state_ != CalibrationState::kWaiting) {
      // No IMU: nothing measures the accelerations and the yaw rate, so integrating the held values
      // would run away; hold the state and let its uncertainty grow.
      // The velocity can change by as much as the car can accelerate.
      MkfProcessNoise hold = cfg_.process;
      hold.vel_m_s2 = cfg_.validity.max_accel_m_s2;
      P_ += process_noise(hold, dt);
      ++stats_.holds;
      rdot_restart_ = true;
    } else {
      predict(dt);
    }
  }

  if (cal_state_ == CalibrationState::kWaiting) {
    calibrate(f);
  }
  if (cal_state_ == CalibrationState::kWaiting) {
    if (standstill(f)) {
      update_standstill();
    }
  } else {
    for (std::size_t i = 0; i < kNumImus; ++i) {
      update_imu(f, i);
    }
  }
  if (single_track) {
    learn_steering_offset(f, dt);
    learn_radii(f, dt);
  }
  update_wheels(f);
  if (single_track) {
    if (cal_state_ != CalibrationState::kWaiting) {
      update_tyres(f);
    }
    update_vy_prior(dt);  // also at standstill, where nothing else tells vy
    bound_outage(f.t_ns);
  }
  if (cfg_.mode == MkfMode::kReference) {
    for (std::size_t i = 0; i < kNumVelocitySources; ++i) {
      update_velocity_sensor(f, i);
    }
  }
  bound_covariance();

  // The yaw acceleration is the yaw-rate estimate differenced. The first cycle with an IMU after a
  // hold (or a restart) corrects a yaw rate the filter did not know, it does not follow the car's
  // rotation: mid-corner after 5 s without sensors that jump (0.08 -> 0.49 rad/s in one cycle) made
  // rdot 17 rad/s^2, whose lever-arm term put the next accelerometer update's ay 2.1 m/s^2 off at
  // std 0.34 (app_mkf_faults). The differencing starts over from this cycle's yaw rate instead.
  if (rdot_restart_ && any_imu) {
    rdot_ = 0.0;
    rdot_restart_ = false;
  } else if (dt > 0.0) {
    const double raw = (x_(kR) - prev_r_) / dt;
    const double alpha = dt / (cfg_.yaw_acc_filter_s + dt);
    rdot_ += alpha * (raw - rdot_);
  }
  prev_r_ = x_(kR);
  publish(f.t_ns);
}

void MixedKalmanFilter::update_health(const ZohFrame& f) noexcept {
  auto set = [this](MkfSensor s, SensorHealth h) noexcept {
    SensorHealth& cur = health_[sensor_index(s)];
    if (h != cur) {
      if (h == SensorHealth::kStale) {
        ++stats_.stale_events;
      } else if (h == SensorHealth::kFrozen) {
        ++stats_.frozen_events;
      }
    }
    cur = h;
  };
  for (std::size_t i = 0; i < kNumImus; ++i) {
    const Held<ImuReading>& h = f.imu[i];
    SensorHealth s = age_health(h, cfg_.staleness.imu_ns[i]);
    if (s == SensorHealth::kOk && h.fresh()) {
      const ImuReading& v = h.value;
      const ImuReading& last = last_imu_[i];
      // Bitwise-identical readings: a real, noisy sensor practically never repeats all three values.
      const bool same = v.ax_m_s2 == last.ax_m_s2 && v.ay_m_s2 == last.ay_m_s2 &&  // NOLINT
                        v.yaw_rate_rad_s == last.yaw_rate_rad_s;
      imu_repeats_[i] = same ? imu_repeats_[i] + 1 : 0;
      last_imu_[i] = v;
    }
    if (s == SensorHealth::kOk && cfg_.imu_freeze_repeats > 0 && imu_repeats_[i] >= cfg_.imu_freeze_repeats) {
      s = SensorHealth::kFrozen;
    }
    set(imu_sensor(i), s);
  }
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    set(wheel_sensor(i), age_health(f.wheel[i], cfg_.staleness.wheel_ns));
  }
  set(MkfSensor::kSteering, steering_health(f));
  for (std::size_t i = 0; i < kNumVelocitySources; ++i) {
    set(velocity_sensor(i), age_health(f.velocity[i], cfg_.staleness.velocity_ns[i]));
  }
}

SensorHealth MixedKalmanFilter::steering_health(const ZohFrame& f) noexcept {
  const SensorHealth s = age_health(f.steering, cfg_.staleness.steering_ns);
  if (cfg_.model != MkfModel::kSingleTrack || cfg_.mode == MkfMode::kReference ||
      !(cfg_.steering_freeze_span_rad > 0.0)) {
    return s;
  }
  // A run of repeats, and the span of angles the car asked for during it, start over at every new angle and
  // after every stale spell (a sensor back from one has to show its freeze again).
  if (s == SensorHealth::kOk && f.steering.fresh()) {
    const double d = f.steering.value.delta_rad;
    if (d == last_steer_rad_) {  // NOLINT: bitwise repeats, as the IMUs'
      ++steer_repeats_;
    } else {
      restart_steering_freeze_test();
    }
    last_steer_rad_ = d;
    // The angle the yaw rate asks for where that is known (steering_offset.hpp): the tyres near enough linear.
    const SteeringOffsetConfig& c = steer_est_.config();
    if (steer_repeats_ > 0 && x_(kVx) > c.min_speed_m_s && std::fabs(x_(kAy)) < cfg_.steering_freeze_max_ay_m_s2) {
      const double kin = steer_est_.predicted_angle_rad(x_(kR), x_(kVx), x_(kAy), geo_.lf_m() + geo_.lr_m());
      steer_kin_min_ = std::fmin(steer_kin_min_, kin);
      steer_kin_max_ = std::fmax(steer_kin_max_, kin);
    }
  } else if (s != SensorHealth::kOk) {
    restart_steering_freeze_test();
  }
  const bool frozen = steer_repeats_ >= cfg_.steering_freeze_min_repeats &&
                      steer_kin_max_ - steer_kin_min_ > cfg_.steering_freeze_span_rad;
  return s == SensorHealth::kOk && frozen ? SensorHealth::kFrozen : s;
}

void MixedKalmanFilter::restart_steering_freeze_test() noexcept {
  steer_repeats_ = 0;
  steer_kin_min_ = std::numeric_limits<double>::infinity();
  steer_kin_max_ = -std::numeric_limits<double>::infinity();
}

bool MixedKalmanFilter::standstill(const ZohFrame& f) const noexcept {
  int healthy_wheels = 0;
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    if (!healthy(wheel_sensor(i))) {
      continue;
    }
    const double w = f.wheel[i].value.omega_rad_s;
    if (!(std::fabs(w) <= cfg_.bias.standstill_omega_rad_s)) {
      return false;  // moving, or a non-finite reading
    }
    ++healthy_wheels;
  }
  return healthy_wheels >= 2;
}

void MixedKalmanFilter::calibrate(const ZohFrame& f) noexcept {
  bool moving = false;
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    if (healthy(wheel_sensor(i)) && std::fabs(f.wheel[i].value.omega_rad_s) > cfg_.bias.standstill_omega_rad_s) {
      moving = true;
    }
  }
  // With no wheel speed (a car without them, or all silent) standstill cannot be seen: as when it moved
  // off, the calibration ends with what it has (the IMUs stay uncalibrated) instead of waiting for ever
  // with the IMU updates off (the yaw rate and accelerations were held at 0 on such a car).
  if (!any_healthy_wheel()) {
    moving = true;
  }
  cal_moving_run_ = moving ? cal_moving_run_ + 1 : 0;
  const bool still = !moving && standstill(f);
  if (still) {
    if (!cal_started_) {
      cal_started_ = true;
      cal_start_ns_ = f.t_ns;
    }
    for (std::size_t i = 0; i < kNumImus; ++i) {
      const Held<ImuReading>& h = f.imu[i];
      if (!h.fresh() || !healthy(imu_sensor(i))) {
        continue;
      }
      const ImuReading& v = h.value;
      // The negated comparisons also reject NaN/Inf readings.
      if (!(std::fabs(v.yaw_rate_rad_s) <= cfg_.bias.max_gyro_rad_s) ||
          !(std::fabs(v.ax_m_s2) <= cfg_.bias.max_accel_m_s2) || !(std::fabs(v.ay_m_s2) <= cfg_.bias.max_accel_m_s2)) {
        continue;
      }
      cal_sum_[i][0] += v.ax_m_s2;
      cal_sum_[i][1] += v.ay_m_s2;
      cal_sum_[i][2] += v.yaw_rate_rad_s;
      ++cal_n_[i];
    }
  }
  const bool window_done = cal_started_ && f.t_ns - cal_start_ns_ >= cfg_.bias.window_ns;
  const bool moved_off = cal_moving_run_ >= cfg_.bias.moving_steps;
  if (!(window_done || moved_off)) {
    return;
  }
  for (std::size_t i = 0; i < kNumImus; ++i) {
    if (cal_n_[i] >= cfg_.bias.min_samples && cal_n_[i] > 0) {
      const double n = static_cast<double>(cal_n_[i]);
      bias_[i] = ImuBias{cal_sum_[i][0] / n, cal_sum_[i][1] / n, cal_sum_[i][2] / n, true};
    }
  }
  cal_state_ = CalibrationState::kDone;
}

void MixedKalmanFilter::predict(double dt) noexcept {
  r_delay_s_ += dt;  // the yaw rate is a random walk: its prediction holds the value, whose time recedes
  const Covariance F = propagation_jacobian(x_, dt);
  x_ = propagate(x_, dt);
  P_ = F * P_ * F.transpose() + process_noise(cfg_.process, dt);
  if (cfg_.model == MkfModel::kSingleTrack) {
    P_(kGrip, kGrip) += cfg_.tyre.grip_walk * cfg_.tyre.grip_walk * dt;
  }
  symmetrize<kStateDim>(P_);
}

void MixedKalmanFilter::record(MkfUpdate u, const UpdateResult& r) noexcept {
  const std::size_t k = update_index(u);
  info_.attempted[k] = true;
  info_.nis[k] = r.nis;
  info_.applied[k] = r.applied();
  UpdateStats& s = stats_.update[k];
  switch (r.outcome) {
    case UpdateOutcome::kApplied:
      ++s.applied;
      break;
    case UpdateOutcome::kGated:
      ++s.gated;
      break;
    case UpdateOutcome::kSingular:
      ++s.singular;
      break;
  }
}

void MixedKalmanFilter::update_standstill() noexcept {
  const Vec<3> z = Vec<3>::Zero();
  Mat<3, 3> R = Mat<3, 3>::Zero();
  R(0, 0) = cfg_.imu[0].gyro_rad_s * cfg_.imu[0].gyro_rad_s;
  R(1, 1) = cfg_.imu[0].accel_m_s2 * cfg_.imu[0].accel_m_s2;
  R(2, 2) = R(1, 1);
  record(MkfUpdate::kStandstill, kf_update_states<kStateDim, 3>(x_, P_, {kR, kAx, kAy}, z, R, 0.0));
}

void MixedKalmanFilter::update_imu(const ZohFrame& f, std::size_t i) noexcept {
  const Held<ImuReading>& h = f.imu[i];
  if (!h.fresh()) {
    return;
  }
  const MkfUpdate yaw = i == 0 ? MkfUpdate::kImu1Yaw : MkfUpdate::kImu2Yaw;
  const MkfUpdate acc = i == 0 ? MkfUpdate::kImu1Accel : MkfUpdate::kImu2Accel;
  if (!healthy(imu_sensor(i))) {
    ++stats_.update[update_index(yaw)].skipped_unhealthy;
    ++stats_.update[update_index(acc)].skipped_unhealthy;
    return;
  }
  const ImuBias& b = bias_[i];
  const MkfImuNoise& n = cfg_.imu[i];
  // Adaptive noise: each channel's noise variance is estimated from the differences of consecutive
  // samples, half their exponentially weighted mean square (white noise of variance v gives differences
  // of variance 2 v, while the car's own accelerations change little in one sample period). Not from the
  // innovations, which also grow when the state lags a change the model does not foresee (a launch):
  // a noise widened by those would make the state lag further. A difference counts at most 9 times the
  // present estimate (one spike does not widen the noise by itself); the first sample after a gap
  // longer than the time constant only restarts the differences.
  const bool adapt = cfg_.model == MkfModel::kSingleTrack && cfg_.imu_noise_adapt_s > 0.0;
  const std::array<double, 3> floor{n.gyro_rad_s * n.gyro_rad_s, n.accel_m_s2 * n.accel_m_s2,
                                    n.accel_m_s2 * n.accel_m_s2};
  std::array<double, 3>& noise = imu_noise_var_[i];
  if (adapt) {
    const std::array<double, 3> sample{h.value.yaw_rate_rad_s, h.value.ax_m_s2, h.value.ay_m_s2};
    const double gap_s = static_cast<double>(f.t_ns - imu_update_ns_[i]) * 1e-9;
    if (imu_update_ns_[i] != 0 && gap_s > 0.0 && gap_s <= cfg_.imu_noise_adapt_s) {
      const double w = gap_s / cfg_.imu_noise_adapt_s;
      for (std::size_t c = 0; c < 3; ++c) {
        const double d = sample[c] - imu_last_sample_[i][c];
        const double now = std::max(floor[c], noise[c]);
        noise[c] += w * (std::min(0.5 * d * d, 9.0 * now) - noise[c]);
      }
    }
    imu_last_sample_[i] = sample;
    imu_update_ns_[i] = f.t_ns;
  }
  // each channel's variance in this update: yaw rate, ax, ay
  const auto variance = [&](std::size_t c) { return adapt ? std::max(floor[c], noise[c]) : floor[c]; };
  {
    Vec<1> z;
    z << h.value.yaw_rate_rad_s - b.yaw_rate_rad_s;
    Mat<1, 1> R;
    R << variance(0);
    // The yaw-rate state's delay (MkfConfig::imu_delay_compensation): this sample measured the car its
    // held age plus the IMU's latency before the grid instant, and the update moves the state's delay
    // towards that by its gain, as it moves the state towards the sample.
    const double gain = P_(kR, kR) / (P_(kR, kR) + R(0, 0));
    const UpdateResult u = kf_update_states<kStateDim, 1>(x_, P_, {kR}, z, R, cfg_.gate_1dof);
    if (u.applied() && std::isfinite(gain)) {
      const double delay_s = static_cast<double>(h.age_ns) * kNsToS + cfg_.imu_latency_s[i];
      r_delay_s_ += gain * (delay_s - r_delay_s_);
    }
    record(yaw, u);
  }
  {
    // Lever arm: the accelerometer at p reads a + rdot x p + r x (r x p); remove the rotational
    // terms with the current yaw-rate and yaw-acceleration estimates, keeping the update linear.
    const Vec2& p = geo_.imu_m[i];
    const Vec<2> rot = accel_at_point(0.0, 0.0, x_(kR), rdot_, p);
    Vec<2> z;
    z << h.value.ax_m_s2 - b.ax_m_s2 - rot(0), h.value.ay_m_s2 - b.ay_m_s2 - rot(1);
    Mat<2, 2> R = Mat<2, 2>::Zero();
    R(0, 0) = variance(1);
    R(1, 1) = variance(2);
    record(acc, kf_update_states<kStateDim, 2>(x_, P_, {kAx, kAy}, z, R, cfg_.gate_2dof));
  }
}

void MixedKalmanFilter::update_wheels(const ZohFrame& f) noexcept {
  bool any_fresh = false;
  for (const Held<WheelReading>& w : f.wheel) {
    any_fresh = any_fresh || w.fresh();
  }
  if (!any_fresh) {
    return;
  }
  follow_grip();  // the IMU updates move the grip too, through its covariance with the accelerations
  const bool steering_ok = healthy(MkfSensor::kSteering);
  const double delta = steering_ok ? steering_rad(f) : 0.0;
  const std::array<double, kNumWheels> fz =
      wheel_loads(slip(), geo_.lf_m(), geo_.lr_m(), geo_.track_m(), x_(kVx), x_(kAx), x_(kAy));

  // The fresh wheel with the least slip ratio SR(T): SR is odd and increasing in the force ratio
  // f = T / (R D Fz) (slip_ratio_from_torque), so the wheel of the least |f| within the map's limit,
  // and only its SR is computed (a tangent and an arcsine, not one per wheel).
  int best = -1;
  bool any_healthy = false;
  double best_ratio = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    if (!healthy(wheel_sensor(i)) || (is_front(i) && !steering_ok)) {
      continue;
    }
    any_healthy = true;
    const double ratio = std::fabs(force_ratio(slip(), f.wheel[i].value.torque_nm, radius_[i], fz[i]));
    if (!f.wheel[i].fresh() || !(ratio <= slip().max_force_ratio)) {
      continue;
    }
    if (ratio < best_ratio) {
      best_ratio = ratio;
      best = static_cast<int>(i);
    }
  }
  if (!any_healthy) {
    ++stats_.update[update_index(MkfUpdate::kWheel)].skipped_unhealthy;
    return;
  }
  double best_abs = std::numeric_limits<double>::infinity();
  if (best >= 0) {
    const auto b = static_cast<std::size_t>(best);
    info_.slip_ratio[b] = slip_ratio_from_torque(slip(), f.wheel[b].value.torque_nm, radius_[b], fz[b]);
    best_abs = std::fabs(info_.slip_ratio[b]);
  }
  if (best < 0 || best_abs > slip().max_abs_slip) {
    ++stats_.wheel_none_usable;
    return;
  }
  const auto w = static_cast<std::size_t>(best);
  const Vec2 p = geo_.wheel_m[w];
  const double radius = radius_[w];
  const double d0 = is_front(w) ? delta : 0.0;
  const double omega0 = f.wheel[w].value.omega_rad_s;
  const double torque0 = f.wheel[w].value.torque_nm;
  const double load = fz[w];
  const MkfWheelNoise& wn = cfg_.wheel;
  const SlipMapConfig& sc = slip();

  info_.wheel_used = best;
  info_.wheel_velocity_cog = move_to_cog(wheel_velocity(d0, omega0, radius, info_.slip_ratio[w]), x_(kR), p);
  if (cfg_.model == MkfModel::kSingleTrack) {
    update_wheel_heading(f, w, d0, load);
    return;
  }

  // Non-additive noise of the wheel's sensors [omega, delta, T], propagated through the
  // measurement by the unscented transform; a rear wheel's angle is exactly 0.
  Mat<3, 3> Qn = Mat<3, 3>::Zero();
  Qn(0, 0) = wn.omega_rad_s * wn.omega_rad_s;
  Qn(1, 1) = is_front(w) ? wn.delta_rad * wn.delta_rad : 1e-12;
  Qn(2, 2) = wn.torque_nm * wn.torque_nm;
  // Additive model error: the SR map's uncertainty grows with |SR|, the unmodelled slip angle with |ay|.
  const double wheel_speed = std::fabs(omega0 * radius);
  const double e_long = wn.slip_rel_uncertainty * best_abs * wheel_speed;
  const double e_lat = wn.slip_angle_per_ay * std::fabs(x_(kAy)) * std::fabs(x_(kVx));
  Mat<2, 2> R = Mat<2, 2>::Zero();
  R(0, 0) = wn.long_m_s * wn.long_m_s + e_long * e_long;
  R(1, 1) = wn.lat_m_s * wn.lat_m_s + e_lat * e_lat;
  // Implicit measurement 0 = v - v_wheel,cog(sensors + n, r): the wheel's velocity moved to the CoG
  // with the yaw rate of each sigma point, compared with the state's CoG velocity.
  // The noise block of the augmented covariance is independent of the state block, so 2 Nx + 1 of the
  // sigma points carry zero sensor noise: they reuse the nominal wheel velocity (no trigonometry).
  const double sr0 = slip_ratio_clamped(sc, torque0, radius, load);
  const Vec<2> u0 = wheel_velocity(d0, omega0, radius, sr0);
  auto h = [&](const Vec<kOutputDim>& xs, const Vec<3>& n) noexcept -> Vec<2> {
    if (n(0) == 0.0 && n(1) == 0.0 && n(2) == 0.0) {  // NOLINT: exact zeros from the sigma-point construction
      return xs.head<2>() - move_to_cog(u0, xs(kR), p);
    }
    const double sr = slip_ratio_clamped(sc, torque0 + n(2), radius, load);
    const Vec<2> u = wheel_velocity(d0 + n(1), omega0 + n(0), radius, sr);
    return xs.head<2>() - move_to_cog(u, xs(kR), p);
  };
  double gate = cfg_.gate_2dof;
  if (cfg_.wheel_reacquire_after > 0 && wheel_gated_run_ >= cfg_.wheel_reacquire_after) {
    gate = 0.0;
    ++stats_.wheel_reacquired;
  }
  // The paper's filter has no grip: its update runs on the other five states (the grip's row and column
  // of P are zero), as it was written, sigma points and weights included.
  Vec<kOutputDim> x5 = x_.head<kOutputDim>();
  Mat<kOutputDim, kOutputDim> P5 = P_.topLeftCorner<kOutputDim, kOutputDim>();
  const UpdateResult r = ukf_update<kOutputDim, 3, 2>(x5, P5, Qn, Vec<2>::Zero(), R, h, UnscentedParams{}, gate);
  x_.head<kOutputDim>() = x5;
  P_.topLeftCorner<kOutputDim, kOutputDim>() = P5;
  wheel_gated_run_ = r.outcome == UpdateOutcome::kGated ? wheel_gated_run_ + 1 : 0;
  record(MkfUpdate::kWheel, r);
}

void MixedKalmanFilter::learn_radii(const ZohFrame& f, double dt) noexcept {
  const WheelRadiusConfig& c = radius_est_.config();
  if (!(c.tau_s > 0.0) || !(dt > 0.0) || cal_state_ == CalibrationState::kWaiting || !healthy(MkfSensor::kSteering)) {
    return;
  }
  const double delta = steering_rad(f);
  if (!(x_(kVx) > c.min_speed_m_s) || !(std::fabs(x_(kR)) < c.max_yaw_rate_rad_s) ||
      !(std::fabs(delta) < c.max_steer_rad) || !(x_(kAx) > -c.max_decel_m_s2)) {
    return;
  }
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    if (!healthy(wheel_sensor(i))) {
      return;
    }
  }
  follow_grip();
  const std::array<double, kNumWheels> fz =
      wheel_loads(slip_now_, geo_.lf_m(), geo_.lr_m(), geo_.track_m(), x_(kVx), x_(kAx), x_(kAy));
  std::array<double, kNumWheels> reading{};
  std::array<double, kNumWheels> expected{};
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    // The car file's radius: the scales are relative to it.
    const double radius = geo_.wheel_radius_m[i];
    const double torque = f.wheel[i].value.torque_nm;
    if (!(std::fabs(force_ratio(slip_now_, torque, radius, fz[i])) <= c.max_force_ratio)) {
      return;
    }
    const double sr = slip_ratio_from_torque(slip_now_, torque, radius, fz[i]);
    reading[i] = f.wheel[i].value.omega_rad_s * radius / (1.0 + sr);
    const Vec2 p = geo_.wheel_m[i];
    const double d = is_front(i) ? delta : 0.0;
    expected[i] = (x_(kVx) - x_(kR) * p.y) * std::cos(d) + (x_(kVy) + x_(kR) * p.x) * std::sin(d);
  }
  if (radius_est_.observe(reading, expected, dt)) {
    for (std::size_t i = 0; i < kNumWheels; ++i) {
      radius_[i] = geo_.wheel_radius_m[i] / radius_est_.scale(i);
    }
  }
}

void MixedKalmanFilter::learn_steering_offset(const ZohFrame& f, double dt) noexcept {
  if (cfg_.mode == MkfMode::kReference || cal_state_ == CalibrationState::kWaiting || !healthy(MkfSensor::kSteering) ||
      !(healthy(MkfSensor::kImu1) || healthy(MkfSensor::kImu2))) {
    return;
  }
  (void)steer_est_.observe(f.steering.value.delta_rad, x_(kR), x_(kVx), x_(kAy), geo_.lf_m() + geo_.lr_m(), dt);
}

void MixedKalmanFilter::update_wheel_heading(const ZohFrame& f, std::size_t w, double delta, double load) noexcept {
  // The wheel's sensors tell its speed along its heading, omega R / (SR + 1), and nothing of its slip
  // angle: implicit measurement 0 = v_wheel . heading - omega R / (SR + 1), with the sensors' noise
  // [omega, delta, T] propagated through it by the unscented transform.
  const Vec2 p = geo_.wheel_m[w];
  const double radius = radius_[w];
  const double omega0 = f.wheel[w].value.omega_rad_s;
  const double torque0 = f.wheel[w].value.torque_nm;
  const MkfWheelNoise& wn = cfg_.wheel;
  const SlipMapConfig& sc = slip_now_;
  const double best_abs = std::fabs(info_.slip_ratio[w]);
  Mat<3, 3> Qn = Mat<3, 3>::Zero();
  Qn(0, 0) = wn.omega_rad_s * wn.omega_rad_s;
  Qn(1, 1) = is_front(w) ? wn.delta_rad * wn.delta_rad : 1e-12;
  Qn(2, 2) = wn.torque_nm * wn.torque_nm;
  const double c0 = std::cos(delta);
  const double s0 = std::sin(delta);
  const double wheel_speed = std::fabs(omega0 * radius);
  const double e_long = wn.heading_slip_rel * best_abs * wheel_speed;
  // The wheel's slip angle at the state: atan(|lateral| / |along its heading|), at most pi/2.
  const double u0 = x_(kVx) - x_(kR) * p.y;
  const double v0 = x_(kVy) + x_(kR) * p.x;
  const double alpha = std::atan2(std::fabs(-u0 * s0 + v0 * c0), std::fabs(u0 * c0 + v0 * s0));
  const double e_alpha = wn.heading_slip_per_rad2 * alpha * alpha * wheel_speed;
  Mat<1, 1> R;
  R << wn.heading_m_s * wn.heading_m_s + e_long * e_long + e_alpha * e_alpha;
  const double sr0 = slip_ratio_clamped(sc, torque0, radius, load);
  const double speed0 = omega0 * radius / (sr0 + 1.0);
  // The SR map is the grip state's: a sigma point with another grip has its own map.
  const double g0 = x_(kGrip);
  auto h = [&](const State& xs, const Vec<3>& n) noexcept -> Vec<1> {
    const double u = xs(kVx) - xs(kR) * p.y;
    const double v = xs(kVy) + xs(kR) * p.x;
    Vec<1> out;
    const bool g_same = same_bits(xs(kGrip), g0);
    if (g_same && n(0) == 0.0 && n(1) == 0.0 && n(2) == 0.0) {  // NOLINT: exact zeros from the sigma points
      out << u * c0 + v * s0 - speed0;
      return out;
    }
    // Each noise sigma point moves one sensor: the others' terms are the nominal ones, bit for bit.
    const double torque = torque0 + n(2);
    const double grip = clamped_grip(xs(kGrip));
    const double sr =
        g_same ? (same_bits(torque, torque0) ? sr0 : slip_ratio_clamped(sc, torque, radius, load))
               : slip_ratio_clamped(slip_map_on_surface(single_track_slip_map(cfg_), grip), torque, radius, load);
    const double d = delta + n(1);
    const bool d0 = same_bits(d, delta);
    out << u * (d0 ? c0 : std::cos(d)) + v * (d0 ? s0 : std::sin(d)) - (omega0 + n(0)) * radius / (sr + 1.0);
    return out;
  };
  double gate = cfg_.gate_1dof;
  if (cfg_.wheel_reacquire_after > 0 && wheel_gated_run_ >= cfg_.wheel_reacquire_after) {
    gate = 0.0;
    ++stats_.wheel_reacquired;
  }
  const UpdateResult r = ukf_update<kStateDim, 3, 1>(x_, P_, Qn, Vec<1>::Zero(), R, h, UnscentedParams{}, gate);
  wheel_gated_run_ = r.outcome == UpdateOutcome::kGated ? wheel_gated_run_ + 1 : 0;
  record(MkfUpdate::kWheel, r);
  if (r.applied()) {
    vx_wheel_ = x_(kVx);
    t_wheel_ns_ = f.t_ns;
    have_wheel_ = true;
  }
}

void MixedKalmanFilter::update_tyres(const ZohFrame& f) noexcept {
  follow_grip();
  const MkfTyreConfig& tc = tyre_now_;
  // The balance compares the forces with the accelerations an IMU measured in this step: with only held
  // IMU samples, the yaw-moment balance (through rdot) would feed back on the yaw rate.
  const bool any_imu =
      (healthy(MkfSensor::kImu1) && f.imu[0].fresh()) || (healthy(MkfSensor::kImu2) && f.imu[1].fresh());
  const bool any_wheel = any_healthy_wheel();
  // The slip angles depend on vx: without a wheel speed the force balance would steer vx by the tyre
  // model alone. Without IMUs nothing measures the accelerations the forces are compared with.
  if (!any_imu || !any_wheel || !healthy(MkfSensor::kSteering) || !(x_(kVx) > tc.min_speed_m_s)) {
    return;
  }
  const double delta = steering_rad(f);
  std::array<double, kNumWheels> torque{};
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    torque[i] = healthy(wheel_sensor(i)) ? f.wheel[i].value.torque_nm : 0.0;
  }
  const std::array<double, kNumWheels> fz =
      wheel_loads(slip_now_, geo_.lf_m(), geo_.lr_m(), geo_.track_m(), x_(kVx), x_(kAx), x_(kAy));
  const double m = slip_now_.mass_kg;
  const double iz = tc.yaw_inertia_kg_m2;
  const TyreForces forces{tc, geo_, delta, torque, fz};
  const TyreBalance b0 = forces.at(x_(kVx), x_(kVy), x_(kR));
  // Friction utilisation: how close the measured acceleration is to what the tyres can give.
  const double util =
      b0.peak_n > 0.0 ? std::fmin(m * std::hypot(x_(kAx), x_(kAy)) / b0.peak_n, tc.util_max) : tc.util_max;
  const double inflate = 1.0 / (1.0 - util * util);
  Mat<2, 2> R = Mat<2, 2>::Zero();
  const double sf = (tc.force_n + tc.force_rel * std::fabs(b0.fy_n)) * inflate;
  const double sm = (tc.moment_nm + tc.force_rel * std::fabs(b0.mz_nm)) * inflate;
  R(0, 0) = sf * sf;
  R(1, 1) = sm * sm;
  const double rdot = rdot_;
  // The forces depend on vx, vy and r only: the centre sigma point and the ones that move only ax
  // or ay (the Cholesky factor's last columns are zero in the first rows) have b0's inputs bit for bit.
  // The others (6 of 11) are evaluated two at a time, so that their Magic Formulas overlap.
  const State x0 = x_;
  constexpr int kSigma = 2 * kStateDim + 1;
  const SigmaBatch h{[&](const Mat<kStateDim, kSigma>& X, Mat<2, kSigma>& Z) noexcept {
    std::array<TyreBalance, kSigma> b{};
    std::array<int, kSigma> todo{};
    std::size_t n = 0;
    for (int i = 0; i < kSigma; ++i) {
      if (same_bits(X(kVx, i), x0(kVx)) && same_bits(X(kVy, i), x0(kVy)) && same_bits(X(kR, i), x0(kR))) {
        b[static_cast<std::size_t>(i)] = b0;
      } else {
        todo[n++] = i;
      }
    }
    for (std::size_t k = 0; k < n; k += 2) {
      const int i0 = todo[k];
      const int i1 = k + 1 < n ? todo[k + 1] : i0;  // an odd one out goes twice
      const std::array<TyreBalance, 2> two =
          forces.at_two({X(kVx, i0), X(kVx, i1)}, {X(kVy, i0), X(kVy, i1)}, {X(kR, i0), X(kR, i1)});
      b[static_cast<std::size_t>(i0)] = two[0];
      b[static_cast<std::size_t>(i1)] = two[1];
    }
    for (int i = 0; i < kSigma; ++i) {
      Z(0, i) = m * X(kAy, i) - b[static_cast<std::size_t>(i)].fy_n;
      Z(1, i) = iz * rdot - b[static_cast<std::size_t>(i)].mz_nm;
    }
  }};
  // The forces are the grip state's, but the update does not estimate it (a Schmidt, or consider, update):
  // the balance's model error near the limit is large and slow, and a grip that followed it took vy with it
  // (tools/eval/README.md, "The grip as a state"). Such an update is the Kalman update with the grip's gain
  // set to zero: the grip and its variance stay, and its covariance with the other states is the full
  // update's (P_xg - K_x S K_g' = P_xg - K_x P_zg either way).
  const double grip = x_(kGrip);
  const double grip_var = P_(kGrip, kGrip);
  const UpdateResult r =
      ukf_update<kStateDim, 0, 2>(x_, P_, Mat<0, 0>{}, Vec<2>::Zero(), R, h, UnscentedParams{}, cfg_.gate_2dof);
  x_(kGrip) = grip;
  P_(kGrip, kGrip) = grip_var;
  record(MkfUpdate::kTyre, r);
}

void MixedKalmanFilter::follow_grip() noexcept {
  if (cfg_.model == MkfModel::kSingleTrack) {
    x_(kGrip) = clamped_grip(x_(kGrip));
  }
  if (same_bits(x_(kGrip), grip_)) {
    return;
  }
  grip_ = x_(kGrip);
  slip_now_ = slip_map_on_surface(single_track_slip_map(cfg_), grip_);
  tyre_now_ = tyre_on_surface(cfg_.tyre, grip_);
}

void MixedKalmanFilter::update_vy_prior(double dt) noexcept {
  if (!(dt > 0.0)) {
    return;
  }
  const Vec<1> z = Vec<1>::Zero();
  Mat<1, 1> R;
  R << cfg_.tyre.vy_prior_m_s * cfg_.tyre.vy_prior_m_s / dt;
  record(MkfUpdate::kVyPrior, kf_update_states<kStateDim, 1>(x_, P_, {kVy}, z, R, 0.0));
}

void MixedKalmanFilter::bound_outage(TimeNs t) noexcept {
  const bool any_wheel = any_healthy_wheel();
  if (any_wheel || !have_wheel_) {
    return;
  }
  // When a wheel speed returns, its first update re-acquires vx ungated: the state has been integrating.
  if (cfg_.wheel_reacquire_after > 0) {
    wheel_gated_run_ = cfg_.wheel_reacquire_after;
  }
  // No wheel speed: vx integrates the IMUs' acceleration. It cannot have changed by more than the
  // car can accelerate since the last wheel update.
  const double span = cfg_.validity.max_accel_m_s2 * static_cast<double>(t - t_wheel_ns_) * kNsToS;
  const double lo = vx_wheel_ - span;
  const double hi = vx_wheel_ + span;
  if (x_(kVx) < lo || x_(kVx) > hi) {
    x_(kVx) = std::fmin(std::fmax(x_(kVx), lo), hi);
    ++stats_.outage_clamps;
  }
}

UpdateResult MixedKalmanFilter::update_observation(const StateObservation& o) noexcept {
  std::array<int, kOutputDim> idx{};
  int k = 0;
  for (int i = 0; i < kOutputDim; ++i) {
    const auto u = static_cast<std::size_t>(i);
    if (std::isfinite(o.value[u]) && std::isfinite(o.variance[u]) && o.variance[u] > 0.0) {
      idx[static_cast<std::size_t>(k++)] = i;
    }
  }
  UpdateResult r;
  switch (k) {
    case 1:
      r = observe_states<1>(x_, P_, idx, o);
      break;
    case 2:
      r = observe_states<2>(x_, P_, idx, o);
      break;
    case 3:
      r = observe_states<3>(x_, P_, idx, o);
      break;
    case 4:
      r = observe_states<4>(x_, P_, idx, o);
      break;
    case 5:
      r = observe_states<5>(x_, P_, idx, o);
      break;
    default:
      return r;
  }
  record(MkfUpdate::kNetwork, r);
  bound_covariance();
  publish(est_.t_ns);
  return r;
}

void MixedKalmanFilter::update_velocity_sensor(const ZohFrame& f, std::size_t i) noexcept {
  const Held<VelocityReading>& h = f.velocity[i];
  if (!h.fresh()) {
    return;
  }
  const MkfUpdate u = i == 0 ? MkfUpdate::kOptical : MkfUpdate::kGnss;
  if (!healthy(velocity_sensor(i))) {
    ++stats_.update[update_index(u)].skipped_unhealthy;
    return;
  }
  // The sensor at p measures v + r x p = [vx - r py, vy + r px]: linear in the state.
  const Vec2& p = geo_.velocity_sensor_m[i];
  Mat<2, kStateDim> H = Mat<2, kStateDim>::Zero();
  H(0, kVx) = 1.0;
  H(0, kR) = -p.y;
  H(1, kVy) = 1.0;
  H(1, kR) = p.x;
  Vec<2> z;
  z << h.value.vx_m_s, h.value.vy_m_s;
  const double s = cfg_.velocity_sensor_m_s[i];
  const Mat<2, 2> R = Mat<2, 2>::Identity() * (s * s);
  double gate = cfg_.gate_2dof;
  std::uint32_t& run = velocity_gated_run_[i];
  if (cfg_.velocity_reacquire_after > 0 && run >= cfg_.velocity_reacquire_after) {
    gate = 0.0;
    ++stats_.velocity_reacquired;
  }
  const UpdateResult r = kf_update<kStateDim, 2>(x_, P_, H, z, R, gate);
  run = r.outcome == UpdateOutcome::kGated ? run + 1 : 0;
  record(u, r);
}

void MixedKalmanFilter::bound_covariance() noexcept {
  if (!x_.allFinite() || !P_.allFinite()) {
    ++stats_.resets;
    init_state();
    return;
  }
  follow_grip();
  symmetrize<kStateDim>(P_);
  for (int i = 0; i < kStateDim; ++i) {
    const double v = P_(i, i);
    const double vmax = i < kOutputDim ? cfg_.max_variance[static_cast<std::size_t>(i)] : kGripMaxVariance;
    if (v > vmax) {
      // Scale row and column i: D P D with D diagonal keeps P positive semi-definite.
      const double s = std::sqrt(vmax / v);
      P_.row(i) *= s;
      P_.col(i) *= s;
      ++stats_.covariance_clamps;
    } else if (v < cfg_.min_variance) {
      P_(i, i) = cfg_.min_variance;  // adding to the diagonal keeps it positive semi-definite
      ++stats_.covariance_clamps;
    }
  }
}

void MixedKalmanFilter::publish(TimeNs t) noexcept {
  est_.t_ns = t;
  est_.vx_m_s = x_(kVx);
  est_.vy_m_s = x_(kVy);
  // The yaw-rate state is the IMUs' samples of a few ms ago (their age at the grid instant plus their
  // latency): it goes out moved forward to the grid instant by that delay with the yaw-acceleration
  // estimate. Only the output: the state stays in step with the accelerations (unmoved: a jerk estimate
  // from their differences is noisier than their lag), with which it propagates vy.
  const bool move = cfg_.model == MkfModel::kSingleTrack && cfg_.imu_delay_compensation;
  est_.yaw_rate_rad_s = x_(kR) + (move ? rdot_ * std::clamp(r_delay_s_, 0.0, kMaxImuDelayS) : 0.0);
  est_.ax_m_s2 = x_(kAx);
  est_.ay_m_s2 = x_(kAy);
  for (int i = 0; i < kOutputDim; ++i) {
    est_.std_dev[static_cast<std::size_t>(i)] = std::sqrt(std::fmax(P_(i, i), 0.0));
  }
  est_.initialised = have_time_;
  est_.calibration = cal_state_;
  est_.grip = cfg_.model == MkfModel::kSingleTrack ? x_(kGrip) : 1.0;
  est_.wheel_radius_m = radius_;
  est_.steering_offset_rad = steer_est_.offset_rad();
  const bool any_wheel = any_healthy_wheel();
  const bool any_imu = healthy(MkfSensor::kImu1) || healthy(MkfSensor::kImu2);
  const bool velocity_sensor =
      cfg_.mode == MkfMode::kReference && (healthy(MkfSensor::kOptical) || healthy(MkfSensor::kGnss));
  const bool vx_sensors = any_imu && (any_wheel || velocity_sensor);
  est_.speed_scale_std = velocity_sensor ? 0.0 : radius_est_.speed_scale_std();
  const std::array<bool, kOutputDim> alive{
      {vx_sensors, vx_sensors && (healthy(MkfSensor::kSteering) || velocity_sensor), any_imu, any_imu, any_imu}};
  for (std::size_t i = 0; i < static_cast<std::size_t>(kOutputDim); ++i) {
    est_.valid[i] = have_time_ && alive[i] && est_.std_dev[i] < cfg_.validity.max_std[i];
  }
}

}  // namespace velest::estimation
