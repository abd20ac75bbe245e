// The Mixed Kalman Filter on synthetic drives whose true state is known.
#include "velest/estimation/mkf.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <utility>
#include <vector>

#include "synthetic_drive.hpp"
#include "velest/platform/alloc_counter.hpp"

namespace ve = velest::estimation;
namespace vt = velest::estimation::test;

namespace {

// The paper's filter unless a test names the model: these synthetic drives have no tyre forces.
ve::MkfConfig config(ve::MkfMode mode, ve::MkfModel model = ve::MkfModel::kPaper) {
  ve::MkfConfig c;
  c.mode = mode;
  c.model = model;
  return c;
}

vt::Rmse run(const vt::SyntheticConfig& sc, const ve::MkfConfig& mc, double t0_s,
             ve::MixedKalmanFilter* out = nullptr) {
  const vt::SyntheticDrive d = vt::make_drive(sc);
  ve::MixedKalmanFilter mkf(mc, ve::VehicleGeometry{});
  const std::vector<ve::MkfEstimate> e = vt::run_filter(d, mkf);
  if (out != nullptr) {
    *out = mkf;
  }
  return vt::rmse(d, e, t0_s);
}

// The zero-order-hold frames of a synthetic drive (as a baseline filter saw them).
std::vector<ve::ZohFrame> frames_of(const vt::SyntheticDrive& d) {
  std::vector<ve::ZohFrame> frames;
  ve::MixedKalmanFilter tmp(config(ve::MkfMode::kBaseline), ve::VehicleGeometry{});
  (void)vt::run_filter(d, tmp, &frames);
  return frames;
}

}  // namespace

TEST(Mkf, BaselineTracksANoSlipDrive) {
  vt::SyntheticConfig sc;
  ve::MixedKalmanFilter mkf(config(ve::MkfMode::kBaseline), ve::VehicleGeometry{});
  const vt::Rmse e = run(sc, config(ve::MkfMode::kBaseline), 2.5, &mkf);
  EXPECT_LT(e.vx, 0.15);
  EXPECT_LT(e.vy, 0.15);
  EXPECT_LT(e.r, 0.01);
  EXPECT_LT(e.ax, 0.3);
  EXPECT_LT(e.ay, 0.3);
  EXPECT_GT(mkf.stats().update[static_cast<std::size_t>(ve::MkfUpdate::kWheel)].applied, 1000U);
  EXPECT_EQ(mkf.stats().resets, 0U);
}

TEST(Mkf, ReferenceModeFollowsSideslipThatTheBaselineMisses) {
  vt::SyntheticConfig sc;
  sc.rear_slip_rad = 0.06;  // the rear axle slides: its lateral velocity is 0.06 * r * vx
  const vt::Rmse base = run(sc, config(ve::MkfMode::kBaseline), 2.5);
  const vt::Rmse ref = run(sc, config(ve::MkfMode::kReference), 2.5);
  EXPECT_LT(ref.vy, 0.08);
  EXPECT_LT(ref.vx, 0.08);
  EXPECT_GT(base.vy, 2.0 * ref.vy);  // the wheel measurement assumes the wheels roll along their heading
}

TEST(Mkf, StandstillBiasCalibration) {
  vt::SyntheticConfig sc;
  sc.duration_s = 4.0;
  const vt::SyntheticDrive d = vt::make_drive(sc);
  ve::MixedKalmanFilter mkf(config(ve::MkfMode::kBaseline), ve::VehicleGeometry{});
  const std::vector<ve::MkfEstimate> e = vt::run_filter(d, mkf);
  EXPECT_EQ(e.front().calibration, ve::CalibrationState::kWaiting);
  EXPECT_EQ(e.back().calibration, ve::CalibrationState::kDone);
  for (std::size_t i = 0; i < ve::kNumImus; ++i) {
    const ve::ImuBias& b = mkf.bias(static_cast<ve::ImuId>(i));
    ASSERT_TRUE(b.calibrated);
    EXPECT_NEAR(b.ax_m_s2, sc.bias[i].ax_m_s2, 0.03) << i;
    EXPECT_NEAR(b.ay_m_s2, sc.bias[i].ay_m_s2, 0.03) << i;
    EXPECT_NEAR(b.yaw_rate_rad_s, sc.bias[i].yaw_rate_rad_s, 0.001) << i;
  }
  // Without calibration the yaw-rate estimate carries the mean gyro bias.
  ve::MkfConfig nocal = config(ve::MkfMode::kBaseline);
  nocal.bias.enabled = false;
  vt::SyntheticConfig sc2 = sc;
  sc2.duration_s = 8.0;
  const vt::Rmse with = run(sc2, config(ve::MkfMode::kBaseline), 1.5);
  const vt::Rmse without = run(sc2, nocal, 1.5);
  EXPECT_LT(with.r, 0.5 * without.r);
}

TEST(Mkf, CalibrationEndsWhenTheCarMovesOff) {
  vt::SyntheticConfig sc;
  sc.standstill_s = 0.2;  // shorter than min_samples of IMU2 allow: no bias for it
  sc.duration_s = 3.0;
  ve::MixedKalmanFilter mkf(config(ve::MkfMode::kBaseline), ve::VehicleGeometry{});
  const std::vector<ve::MkfEstimate> e = vt::run_filter(vt::make_drive(sc), mkf);
  EXPECT_EQ(e.back().calibration, ve::CalibrationState::kDone);
  EXPECT_FALSE(mkf.bias(ve::ImuId::kImu2).calibrated);
}

TEST(Mkf, FrozenImuIsDetectedAndRejected) {
  vt::SyntheticConfig clean;
  clean.duration_s = 16.0;
  vt::SyntheticConfig frozen = clean;
  frozen.imu2_freeze_at_s = 9.0;  // IMU2 keeps sending its last (wrong) reading
  frozen.imu2_frozen_offset_ay = 4.0;

  ve::MixedKalmanFilter mkf(config(ve::MkfMode::kBaseline), ve::VehicleGeometry{});
  const vt::Rmse good = run(clean, config(ve::MkfMode::kBaseline), 9.0);
  const vt::Rmse detected = run(frozen, config(ve::MkfMode::kBaseline), 9.0, &mkf);
  EXPECT_EQ(mkf.health(ve::MkfSensor::kImu2), ve::SensorHealth::kFrozen);
  EXPECT_EQ(mkf.health(ve::MkfSensor::kImu1), ve::SensorHealth::kOk);
  EXPECT_GE(mkf.stats().frozen_events, 1U);
  EXPECT_GT(mkf.stats().update[static_cast<std::size_t>(ve::MkfUpdate::kImu2Accel)].skipped_unhealthy, 500U);
  EXPECT_LT(detected.ay, good.ay + 0.05);
  EXPECT_LT(detected.r, good.r + 0.005);

  // The same drive with freeze detection and gating off: the frozen IMU corrupts the estimate.
  ve::MkfConfig blind = config(ve::MkfMode::kBaseline);
  blind.imu_freeze_repeats = 0;
  blind.gate_1dof = 0.0;
  blind.gate_2dof = 0.0;
  const vt::Rmse corrupted = run(frozen, blind, 9.0);
  EXPECT_GT(corrupted.ay, good.ay + 0.5);
}

TEST(Mkf, FrozenSteeringIsFoundWhenTheCarTurnsAndAgainAfterAStaleSpell) {
  // Cornering at 14 m/s within the tyres' linear range (r = 0.35 sin(2 pi (t - 4.8) / 6): |ay| < 5 m/s^2, the
  // angle the yaw rate asks for swinging by +-0.038 rad). The steering sensor freezes at 12.3 s (a peak of r:
  // frames keep coming with that angle), goes silent 17.3-18.3 s and comes back still frozen.
  vt::SyntheticConfig sc;
  sc.duration_s = 24.0;
  sc.yaw_amp_rad_s = 0.35;
  std::vector<ve::ZohFrame> frames = frames_of(vt::make_drive(sc));
  constexpr ve::TimeNs kFreeze = 12'300'000'000;
  constexpr ve::TimeNs kSilent = 17'300'000'000;
  constexpr ve::TimeNs kBack = 18'300'000'000;
  double held = 0.0;
  for (ve::ZohFrame& f : frames) {
    ve::Held<ve::SteeringReading>& s = f.steering;
    if (f.t_ns < kFreeze) {
      held = s.value.delta_rad;
    } else if (f.t_ns >= kSilent && f.t_ns < kBack) {
      s.value.delta_rad = held;
      s.new_samples = 0;
      s.sample_t_ns = kSilent;
      s.age_ns = f.t_ns - kSilent;
    } else {
      s.value.delta_rad = held;
    }
  }
  ve::MixedKalmanFilter mkf(config(ve::MkfMode::kBaseline, ve::MkfModel::kSingleTrack), ve::VehicleGeometry{});
  ve::TimeNs first = -1;
  ve::TimeNs again = -1;
  bool stale = false;
  for (const ve::ZohFrame& f : frames) {
    mkf.step(f);
    const ve::SensorHealth h = mkf.health(ve::MkfSensor::kSteering);
    if (f.t_ns < kFreeze) {
      ASSERT_EQ(h, ve::SensorHealth::kOk) << f.t_ns;
    }
    if (h == ve::SensorHealth::kFrozen && f.t_ns < kSilent && first < 0) {
      first = f.t_ns;
    }
    stale = stale || (f.t_ns >= kSilent && f.t_ns < kBack && h == ve::SensorHealth::kStale);
    if (h == ve::SensorHealth::kFrozen && f.t_ns >= kBack && again < 0) {
      again = f.t_ns;
    }
  }
  // Found once r has moved the angle by 0.02 rad from its peak: about 1 s in.
  ASSERT_GE(first, kFreeze);
  EXPECT_LT(first, kFreeze + 2'000'000'000);
  EXPECT_TRUE(stale);
  // Back from the stale spell the test starts over: 20 repeats alone (0.1 s) do not make it frozen; the angle
  // asked for has to span 0.02 rad again (about 1 s from this peak of r), and then it is.
  ASSERT_GE(again, kBack);
  EXPECT_GT(again, kBack + 500'000'000);
  EXPECT_LT(again, kBack + 2'500'000'000);
  EXPECT_GE(mkf.stats().frozen_events, 2U);
}

TEST(Mkf, SilentImuIsStaleAndRejected) {
  vt::SyntheticConfig sc;
  sc.duration_s = 12.0;
  sc.imu2_freeze_at_s = 8.0;
  sc.imu2_freeze_stops = true;
  ve::MixedKalmanFilter mkf(config(ve::MkfMode::kBaseline), ve::VehicleGeometry{});
  const vt::Rmse e = run(sc, config(ve::MkfMode::kBaseline), 8.0, &mkf);
  EXPECT_EQ(mkf.health(ve::MkfSensor::kImu2), ve::SensorHealth::kStale);
  EXPECT_GE(mkf.stats().stale_events, 1U);
  EXPECT_LT(e.ay, 0.3);
}

TEST(Mkf, NonFiniteInputsNeverReachTheState) {
  vt::SyntheticConfig sc;
  sc.duration_s = 10.0;
  const vt::SyntheticDrive d = vt::make_drive(sc);
  std::vector<ve::ZohFrame> frames;
  ve::MixedKalmanFilter clean(config(ve::MkfMode::kReference), ve::VehicleGeometry{});
  const std::vector<ve::MkfEstimate> ref = vt::run_filter(d, clean, &frames);

  // Corrupt every 7th frame directly (the ZOH would already reject these; the filter must too).
  ve::MixedKalmanFilter mkf(config(ve::MkfMode::kReference), ve::VehicleGeometry{});
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  double worst = 0.0;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    ve::ZohFrame f = frames[k];
    if (k % 7 == 3) {
      switch ((k / 7) % 6) {
        case 0:
          f.imu[0].value.ay_m_s2 = nan;
          break;
        case 1:
          f.imu[1].value.yaw_rate_rad_s = inf;
          break;
        case 2:
          f.wheel[(k / 42) % 4].value.omega_rad_s = nan;
          break;
        case 3:
          f.wheel[(k / 42) % 4].value.torque_nm = -inf;
          break;
        case 4:
          f.steering.value.delta_rad = nan;
          break;
        default:
          f.velocity[0].value.vx_m_s = nan;
          break;
      }
    }
    mkf.step(f);
    ASSERT_TRUE(mkf.state().allFinite()) << k;
    ASSERT_TRUE(mkf.covariance().allFinite()) << k;
    worst = std::fmax(worst, std::fabs(mkf.estimate().vx_m_s - ref[k].vx_m_s));
  }
  EXPECT_EQ(mkf.stats().resets, 0U);
  EXPECT_LT(worst, 0.3);
}

TEST(Mkf, CovarianceStaysSymmetricBoundedPositiveDefinite) {
  vt::SyntheticConfig sc;
  sc.duration_s = 12.0;
  sc.rear_slip_rad = 0.08;
  const vt::SyntheticDrive d = vt::make_drive(sc);
  const std::vector<ve::ZohFrame> frames = frames_of(d);
  ve::MixedKalmanFilter mkf(config(ve::MkfMode::kBaseline), ve::VehicleGeometry{});
  for (const ve::ZohFrame& f : frames) {
    mkf.step(f);
    const ve::Covariance& P = mkf.covariance();
    ASSERT_EQ(P, P.transpose());
    ASSERT_EQ(Eigen::LLT<ve::Covariance>(P).info(), Eigen::Success);
    for (int i = 0; i < ve::kOutputDim; ++i) {
      ASSERT_LE(P(i, i), mkf.config().max_variance[static_cast<std::size_t>(i)] * (1.0 + 1e-12));
    }
  }
}

TEST(Mkf, WheelUpdateUsesTheWheelWithSmallestSlip) {
  vt::SyntheticConfig sc;
  sc.duration_s = 6.0;
  const vt::SyntheticDrive d = vt::make_drive(sc);
  const std::vector<ve::ZohFrame> frames = frames_of(d);
  ve::MixedKalmanFilter mkf(config(ve::MkfMode::kBaseline), ve::VehicleGeometry{});
  int checked = 0;
  for (ve::ZohFrame f : frames) {  // a copy: modified below
    // Load FL with a large drive torque: it must never be chosen while the others are usable.
    f.wheel[0].value.torque_nm += 150.0;
    mkf.step(f);
    const ve::MkfStepInfo& s = mkf.last_step();
    if (s.wheel_used >= 0) {
      const double used = std::fabs(s.slip_ratio[static_cast<std::size_t>(s.wheel_used)]);
      for (std::size_t i = 0; i < ve::kNumWheels; ++i) {
        if (!std::isnan(s.slip_ratio[i]) && f.wheel[i].fresh()) {
          EXPECT_LE(used, std::fabs(s.slip_ratio[i]));
        }
      }
      EXPECT_NE(s.wheel_used, 0);
      ++checked;
    }
  }
  EXPECT_GT(checked, 500);
}

TEST(Mkf, StepDoesNotAllocate) {
  ASSERT_TRUE(velest::platform::alloc_counter_linked());
  vt::SyntheticConfig sc;
  sc.duration_s = 8.0;
  sc.imu2_freeze_at_s = 6.0;
  const vt::SyntheticDrive d = vt::make_drive(sc);
  std::vector<ve::ZohFrame> frames;
  ve::MixedKalmanFilter tmp(config(ve::MkfMode::kReference), ve::VehicleGeometry{});
  (void)vt::run_filter(d, tmp, &frames);
  ve::MixedKalmanFilter mkf(config(ve::MkfMode::kReference), ve::VehicleGeometry{});
  velest::platform::AllocationCounter c;
  for (const ve::ZohFrame& f : frames) {
    mkf.step(f);
  }
  EXPECT_EQ(c.count(), 0U);
  EXPECT_GT(mkf.stats().steps, 1000U);
}

TEST(Mkf, AnObservationOfSomeStatesIsAGatedLinearUpdate) {
  vt::SyntheticConfig sc;
  sc.duration_s = 6.0;
  const vt::SyntheticDrive d = vt::make_drive(sc);
  const std::vector<ve::ZohFrame> frames = frames_of(d);
  ve::MixedKalmanFilter mkf(config(ve::MkfMode::kBaseline, ve::MkfModel::kSingleTrack), ve::VehicleGeometry{});
  for (const ve::ZohFrame& f : frames) {
    mkf.step(f);
  }
  const ve::State x = mkf.state();
  const ve::Covariance P = mkf.covariance();
  const auto network = static_cast<std::size_t>(ve::MkfUpdate::kNetwork);

  // Nothing observed: no update, nothing counted.
  ve::StateObservation none;
  none.variance.fill(std::numeric_limits<double>::quiet_NaN());
  EXPECT_EQ(mkf.update_observation(none).outcome, ve::UpdateOutcome::kSingular);
  EXPECT_EQ(mkf.stats().update[network].applied + mkf.stats().update[network].gated, 0U);

  // vy observed 0.1 m/s above the estimate with the state's own variance: the standard KF result
  // (half-way, variance halved), the other states moved by their correlation only.
  ve::StateObservation o;
  o.variance.fill(0.0);
  o.value[ve::kVy] = x(ve::kVy) + 0.1;
  o.variance[ve::kVy] = P(ve::kVy, ve::kVy);
  const ve::UpdateResult r = mkf.update_observation(o);
  ASSERT_TRUE(r.applied());
  EXPECT_NEAR(mkf.state()(ve::kVy), x(ve::kVy) + 0.05, 1e-9);
  EXPECT_NEAR(mkf.covariance()(ve::kVy, ve::kVy), 0.5 * P(ve::kVy, ve::kVy), 1e-12);
  EXPECT_NEAR(mkf.state()(ve::kVx), x(ve::kVx) + 0.05 * P(ve::kVx, ve::kVy) / P(ve::kVy, ve::kVy), 1e-9);
  EXPECT_NEAR(r.nis, 0.01 / (2.0 * P(ve::kVy, ve::kVy)), 1e-9);
  EXPECT_DOUBLE_EQ(mkf.estimate().vy_m_s, mkf.state()(ve::kVy));  // published again
  EXPECT_EQ(mkf.stats().update[network].applied, 1U);

  // Two states far outside their uncertainty: gated by the 2-dof chi-square test, state untouched.
  const ve::State before = mkf.state();
  ve::StateObservation far;
  far.value[ve::kVx] = before(ve::kVx) + 5.0;
  far.value[ve::kVy] = before(ve::kVy) - 5.0;
  far.variance[ve::kVx] = 0.01;
  far.variance[ve::kVy] = 0.01;
  const ve::UpdateResult g = mkf.update_observation(far);
  EXPECT_EQ(g.outcome, ve::UpdateOutcome::kGated);
  EXPECT_GT(g.nis, ve::kChi2_999_2dof);
  EXPECT_EQ(mkf.state(), before);
  EXPECT_EQ(mkf.stats().update[network].gated, 1U);
}

TEST(Mkf, SingleTrackStepDoesNotAllocate) {
  ASSERT_TRUE(velest::platform::alloc_counter_linked());
  vt::SyntheticConfig sc;
  sc.duration_s = 8.0;
  const vt::SyntheticDrive d = vt::make_drive(sc);
  const std::vector<ve::ZohFrame> frames = frames_of(d);
  ve::MixedKalmanFilter mkf(config(ve::MkfMode::kBaseline, ve::MkfModel::kSingleTrack), ve::VehicleGeometry{});
  ve::StateObservation o;
  o.variance[ve::kVy] = 0.04;
  velest::platform::AllocationCounter c;
  for (const ve::ZohFrame& f : frames) {
    mkf.step(f);
    o.value[ve::kVy] = mkf.estimate().vy_m_s;
    (void)mkf.update_observation(o);
  }
  EXPECT_EQ(c.count(), 0U);
  EXPECT_GT(mkf.stats().update[static_cast<std::size_t>(ve::MkfUpdate::kTyre)].applied, 500U);
  EXPECT_EQ(mkf.stats().resets, 0U);
}

// IMU delay (single-track model, MkfConfig::imu_delay_compensation): IMUs that sample 4 and 6 ms before
// their stamps, and IMU2's 8 ms period unsynchronised with the 5 ms grid, make the yaw-rate state lag the
// car. The yaw rate goes out moved forward by the state's delay: the lag fitted to its error (error
// against the true yaw acceleration) falls from 5.5-6 ms to about 1, its RMSE by a third without sensor
// noise (other errors remain) and by two thirds with it, and nothing else
// changes (the state is not moved: vx, vy, ax, ay and every std are bit for bit the same). The paper's
// model never moves it.
TEST(Mkf, YawRateGoesOutMovedForwardByTheImusDelay) {
  vt::SyntheticConfig sc;
  sc.imu_latency_s = {0.004, 0.006};
  sc.yaw_period_s = 2.0;  // yaw acceleration up to 2.5 rad/s^2
  const auto run_with = [&](bool noise, ve::MkfModel model, bool compensate, bool latency_known) {
    vt::SyntheticConfig c = sc;
    c.noise = noise;
    ve::MkfConfig mc = config(ve::MkfMode::kBaseline, model);
    mc.imu_delay_compensation = compensate;
    if (latency_known) {
      mc.imu_latency_s = {0.004, 0.006};
    }
    ve::MixedKalmanFilter mkf(mc, ve::VehicleGeometry{});
    return vt::run_filter(vt::make_drive(c), mkf);
  };
  const vt::SyntheticDrive truth = vt::make_drive(sc);
  struct Fit {
    double lag_s, rmse;
  };
  // the lag that best explains the yaw-rate error (error = -lag x yaw acceleration), and the RMSE
  const auto fit = [&](const std::vector<ve::MkfEstimate>& e) {
    double er = 0.0;
    double rr = 0.0;
    double ee = 0.0;
    std::size_t n = 0;
    for (std::size_t k = 1; k + 1 < e.size(); ++k) {
      if (truth.truth[k].t_ns < 6'000'000'000) {
        continue;
      }
      const double rdot = (truth.truth[k + 1].r - truth.truth[k - 1].r) / 0.010;
      const double err = e[k].yaw_rate_rad_s - truth.truth[k].r;
      er += err * rdot;
      rr += rdot * rdot;
      ee += err * err;
      ++n;
    }
    return Fit{-er / rr, std::sqrt(ee / static_cast<double>(n))};
  };
  const ve::MkfConfig defaults;
  ASSERT_TRUE(defaults.imu_delay_compensation);  // on by default
  for (const bool noise : {false, true}) {
    SCOPED_TRACE(noise ? "with sensor noise" : "without sensor noise");
    const auto off = run_with(noise, ve::MkfModel::kSingleTrack, false, true);
    const auto on = run_with(noise, ve::MkfModel::kSingleTrack, true, true);
    const auto age_only = run_with(noise, ve::MkfModel::kSingleTrack, true, false);
    const Fit f_off = fit(off);
    const Fit f_on = fit(on);
    const Fit f_age = fit(age_only);
    EXPECT_GT(f_off.lag_s, 0.004);
    EXPECT_LT(f_off.lag_s, 0.008);
    EXPECT_LT(std::abs(f_on.lag_s), 0.0015);
    // the held age alone (IMU2's; IMU1 samples on the grid): the configured latencies still missing
    EXPECT_GT(f_age.lag_s, f_on.lag_s + 0.003);
    EXPECT_LT(f_age.lag_s, f_off.lag_s);
    EXPECT_LT(f_on.rmse, 0.8 * f_off.rmse) << f_on.rmse << " against " << f_off.rmse;
    ASSERT_EQ(on.size(), off.size());
    for (std::size_t k = 0; k < on.size(); ++k) {
      ASSERT_EQ(on[k].vx_m_s, off[k].vx_m_s) << k;
      ASSERT_EQ(on[k].vy_m_s, off[k].vy_m_s) << k;
      ASSERT_EQ(on[k].ax_m_s2, off[k].ax_m_s2) << k;
      ASSERT_EQ(on[k].ay_m_s2, off[k].ay_m_s2) << k;
      ASSERT_EQ(on[k].std_dev, off[k].std_dev) << k;
      ASSERT_EQ(on[k].valid, off[k].valid) << k;
    }
    const auto paper_on = run_with(noise, ve::MkfModel::kPaper, true, true);
    const auto paper_off = run_with(noise, ve::MkfModel::kPaper, false, true);
    for (std::size_t k = 0; k < paper_on.size(); ++k) {
      ASSERT_EQ(paper_on[k].yaw_rate_rad_s, paper_off[k].yaw_rate_rad_s) << k;
    }
  }
}

// Adaptive IMU noise (single-track model, MkfConfig::imu_noise_adapt_s): IMUs three times noisier than
// the configured floors (vibration on a rough surface) widen the accelerations' std until it covers the
// errors, where the fixed noises leave them overconfident; IMUs quieter than the floors keep them.
TEST(Mkf, ImuNoiseFollowsItsSamplesAboveItsFloor) {
  const auto coverage = [](double imu_noise, double adapt_s, double* median_std) {
    vt::SyntheticConfig sc;
    sc.imu_accel_noise = imu_noise;
    sc.yaw_amp_rad_s = 0.0;  // straight on: these drives have no tyre forces for the lateral balance
    const vt::SyntheticDrive d = vt::make_drive(sc);
    ve::MkfConfig mc = config(ve::MkfMode::kBaseline, ve::MkfModel::kSingleTrack);
    mc.imu_noise_adapt_s = adapt_s;
    ve::MixedKalmanFilter mkf(mc, ve::VehicleGeometry{});
    const std::vector<ve::MkfEstimate> e = vt::run_filter(d, mkf);
    std::size_t n = 0;
    std::size_t inside = 0;
    std::vector<double> sd;
    for (std::size_t k = 0; k < e.size(); ++k) {
      if (d.truth[k].t_ns < 3'000'000'000) {
        continue;
      }
      for (const auto& [err, s] :
           {std::pair{e[k].ax_m_s2 - d.truth[k].ax, e[k].std_dev[static_cast<std::size_t>(ve::kAx)]},
            std::pair{e[k].ay_m_s2 - d.truth[k].ay, e[k].std_dev[static_cast<std::size_t>(ve::kAy)]}}) {
        ++n;
        if (std::abs(err) <= 2.0 * s) {
          ++inside;
        }
        sd.push_back(s);
      }
    }
    std::nth_element(sd.begin(), sd.begin() + static_cast<std::ptrdiff_t>(sd.size() / 2), sd.end());
    *median_std = sd[sd.size() / 2];
    return static_cast<double>(inside) / static_cast<double>(n);
  };
  const ve::MkfConfig defaults;
  ASSERT_GT(defaults.imu_noise_adapt_s, 0.0);  // on by default
  double sd_fixed = 0.0;
  double sd_adapt = 0.0;
  // noisy IMUs: within 2 std about 95% with the adaptation, far fewer without
  const double fixed = coverage(0.75, 0.0, &sd_fixed);
  const double adapted = coverage(0.75, defaults.imu_noise_adapt_s, &sd_adapt);
  EXPECT_LT(fixed, 0.85);
  EXPECT_GT(adapted, 0.92);
  EXPECT_GT(sd_adapt, 1.5 * sd_fixed);
  // quiet IMUs (the synthetic drive's default 0.08, below the floors): the floors hold
  const double quiet_fixed = coverage(0.08, 0.0, &sd_fixed);
  const double quiet_adapted = coverage(0.08, defaults.imu_noise_adapt_s, &sd_adapt);
  EXPECT_NEAR(sd_adapt, sd_fixed, 0.1 * sd_fixed);
  EXPECT_NEAR(quiet_adapted, quiet_fixed, 0.02);
}
