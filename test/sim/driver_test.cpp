// The limit driver's technique (driver.hpp, tools/sim/README.md "The driver"), measured on
// drives of Formula Student rules layouts (each has a hairpin of >= 9 m outside diameter):
// trail braking grows with aggression (a calm driver brakes in a straight line), an aggressive
// driver's exits are power oversteer (the rear past the front's slip, caught by winding off
// lock), no drive spins or leaves the track, and hairpins are slow with a large steering angle.
// Thresholds from the figures measured on track seeds 1 and 2 (60 s each) when the technique was
// added; the figures are printed so that a change shows how far it moved them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "velest/sim/car.hpp"
#include "velest/sim/drive.hpp"

namespace velest::sim {
namespace {

constexpr double kEntrySteer_rad = 0.08;   ///< corner entry/exit: this much steering at least
constexpr double kSteerRate_rad_s = 0.02;  ///< ... and |steer| growing (entry) or falling (exit)
constexpr double kBrakeTorque_Nm = -2.0;   ///< four motors' torque sum below this: braking (regen)
constexpr double kDriveTorque_Nm = 5.0;    ///< ... above this: drive

struct Technique {
  double trail = 0.0;             ///< entry samples braking
  double power_oversteer = 0.0;   ///< exit samples with drive and rear slip angle > front + 0.01 rad
  double rear_slip_ratio = 0.0;   ///< mean rear-axle slip ratio of the exit samples with drive
  double front_slip_ratio = 0.0;  ///< ... front axle
  double wound_off = 0.0;         ///< power-oversteer samples steered below the kinematic angle
  double peak_beta_rear_deg = 0.0;
  double max_lateral_error_m = 0.0;
  double laps = 0.0;
  // hairpins (centreline curvature above 1/7 m)
  double hairpin_mean_speed_m_s = 0.0;
  double hairpin_peak_steer_rad = 0.0;
  double hairpin_saturated = 0.0;  ///< share of hairpin samples at the steering limit
  double hairpin_max_lateral_error_m = 0.0;
};

double axle(const std::array<double, kWheels>& a, std::size_t first) {
  return 0.5 * (std::abs(a[first]) + std::abs(a[first + 1]));
}

Technique measure(std::uint64_t track_seed, double aggression) {
  DriveSpec d;
  d.track = TrackKind::kFsRules;
  d.track_seed = track_seed;
  d.duration_s = 60.0;
  d.aggression = aggression;
  const Track track = make_track(d);
  const DriveResult r = run_drive(d);
  const CarParams& c = kDefaultCar;
  Technique t;
  std::size_t entry = 0;
  std::size_t braking = 0;
  std::size_t exit = 0;
  std::size_t exit_drive = 0;
  std::size_t po = 0;
  std::size_t wound = 0;
  std::size_t hairpin = 0;
  std::size_t saturated = 0;
  const double dt = 1.0 / kTruthRate_hz;
  for (std::size_t i = 1; i + 1 < r.truth.size(); ++i) {
    const TruthRow& w = r.truth[i];
    if (w.vx < 3.0) {
      continue;
    }
    t.peak_beta_rear_deg = std::max(t.peak_beta_rear_deg, std::abs(w.beta_rear) * 180.0 / std::numbers::pi);
    const double steer_rate = (std::abs(r.truth[i + 1].steer) - std::abs(r.truth[i - 1].steer)) / (2.0 * dt);
    double torque = 0.0;
    for (double q : w.motor_torque) {
      torque += q;
    }
    const double a_front = axle(w.alpha, kFL);
    const double a_rear = axle(w.alpha, kRL);
    if (std::abs(w.steer) > kEntrySteer_rad && steer_rate > kSteerRate_rad_s) {
      ++entry;
      braking += torque < kBrakeTorque_Nm ? 1U : 0U;
    }
    if (std::abs(w.steer) > kEntrySteer_rad && steer_rate < -kSteerRate_rad_s) {
      ++exit;
      if (torque > kDriveTorque_Nm) {
        ++exit_drive;
        t.rear_slip_ratio += 0.5 * (w.slip[kRL] + w.slip[kRR]);
        t.front_slip_ratio += 0.5 * (w.slip[kFL] + w.slip[kFR]);
        if (a_rear > a_front + 0.01) {
          ++po;
          // the kinematic angle of this yaw rate; less steering than it: the driver winds off lock
          const double kinematic = c.wheelbase_m() * std::abs(w.r) / w.vx;
          wound += std::copysign(1.0, w.r) * w.steer < kinematic ? 1U : 0U;
        }
      }
    }
    const double along = std::fmod(w.progress_m, track.length_m());
    const auto k = std::min(track.size() - 1, static_cast<std::size_t>(along / track.ds_m()));
    const double h = track.heading(k);
    const double lat = std::abs(-std::sin(h) * (w.x - track.x(k)) + std::cos(h) * (w.y - track.y(k)));
    if (std::abs(track.curvature(k)) > 1.0 / 7.0) {
      ++hairpin;
      t.hairpin_mean_speed_m_s += w.vx;
      t.hairpin_peak_steer_rad = std::max(t.hairpin_peak_steer_rad, std::abs(w.steer));
      saturated += std::abs(w.steer) > 0.98 * c.steering.max_angle_rad ? 1U : 0U;
      t.hairpin_max_lateral_error_m = std::max(t.hairpin_max_lateral_error_m, lat);
    }
  }
  const auto share = [](std::size_t a, std::size_t b) {
    return b > 0 ? static_cast<double>(a) / static_cast<double>(b) : 0.0;
  };
  t.trail = share(braking, entry);
  t.power_oversteer = share(po, exit);
  t.wound_off = share(wound, po);
  t.rear_slip_ratio /= static_cast<double>(std::max<std::size_t>(1, exit_drive));
  t.front_slip_ratio /= static_cast<double>(std::max<std::size_t>(1, exit_drive));
  t.hairpin_mean_speed_m_s /= static_cast<double>(std::max<std::size_t>(1, hairpin));
  t.hairpin_saturated = share(saturated, hairpin);
  t.max_lateral_error_m = r.max_lateral_error_m;
  t.laps = r.truth.back().progress_m / track.length_m();
  std::printf(
      "track seed %llu aggression %.2f: trail %.3f, power oversteer %.3f (slip ratio rear %.3f front %.3f, wound off "
      "%.3f), peak beta_rear %.1f deg, lateral error %.2f m, laps %.2f; hairpins: %.1f m/s, steer %.3f rad, "
      "saturated %.3f, lateral error %.2f m\n",
      static_cast<unsigned long long>(track_seed), aggression, t.trail, t.power_oversteer, t.rear_slip_ratio,
      t.front_slip_ratio, t.wound_off, t.peak_beta_rear_deg, t.max_lateral_error_m, t.laps, t.hairpin_mean_speed_m_s,
      t.hairpin_peak_steer_rad, t.hairpin_saturated, t.hairpin_max_lateral_error_m);
  return t;
}

class Driver : public ::testing::TestWithParam<std::uint64_t> {};

// Measured (track seeds 1, 2): trail 0.24, 0.35 at aggression 1.2; 0.02, 0.00 at 0.8 (before the
// technique: 0.19-0.29 at every aggression, the calm driver braking into the corner too).
TEST_P(Driver, TrailBrakesWhenAggressiveAndBrakesInAStraightLineWhenCalm) {
  const Technique hot = measure(GetParam(), 1.2);
  const Technique calm = measure(GetParam(), 0.8);
  EXPECT_GT(hot.trail, 0.15);
  EXPECT_LT(calm.trail, 0.06);
  EXPECT_GT(hot.trail, 3.0 * calm.trail + 0.05);
}

// Measured (track seeds 1, 2): power oversteer 0.26, 0.30 of the exit samples at aggression 1.2,
// 0.02, 0.03 at 0.8; rear slip ratio 0.067, 0.058 against the front's 0.003; wound off lock (less
// steering than the kinematic angle) in all of them. With the rear sliding more than the front that
// follows from the geometry unless the driver adds lock: the check catches one who steers into it.
TEST_P(Driver, PowerOversteersOutOfCornersWhenAggressiveAndCatchesIt) {
  const Technique hot = measure(GetParam(), 1.2);
  const Technique calm = measure(GetParam(), 0.8);
  EXPECT_GT(hot.power_oversteer, 0.2);
  EXPECT_LT(calm.power_oversteer, 0.1);
  EXPECT_GT(hot.rear_slip_ratio, 5.0 * std::max(hot.front_slip_ratio, 0.005));
  EXPECT_GT(hot.wound_off, 0.8);
}

// Measured (track seeds 1, 2): peak rear-axle sideslip 9.6, 8.3 deg, lateral error 1.23, 0.97 m at
// aggression 1.2 (the layouts are 3-4 m wide); more than a lap in 58 s of driving. Not yet at 1.25-1.3:
// on track seeds 1-4 the car runs up to 4.1 m wide (17 deg; up to 6.6 m and 17.8 deg before the
// technique), its entries 13-15 % over the planned grip in tight sequences.
TEST_P(Driver, NoDriveSpinsOrLeavesTheTrackAndTheLapCompletes) {
  for (double aggression : {0.8, 1.0, 1.2}) {
    const Technique t = measure(GetParam(), aggression);
    EXPECT_LT(t.peak_beta_rear_deg, 15.0) << aggression;
    EXPECT_LT(t.max_lateral_error_m, 1.75) << aggression;
    EXPECT_GT(t.laps, 1.0) << aggression;
  }
}

// Hairpins (centreline radius under 7 m) are driven slowly with a large steering angle, not cut
// and not pinned at the steering limit. Measured (track seeds 1, 2; aggression 0.8, 1.2): mean
// speed 6.1-7.8 m/s, peak steer 0.40 rad (the limit), at the limit 0.10-0.31 of the hairpin samples,
// lateral error 0.64-1.23 m. Before the speed profile planned for the steering room: 7.8-8.8 m/s
// and up to 0.51 at the limit.
TEST_P(Driver, DrivesHairpinsSlowlyWithALargeSteeringAngle) {
  for (double aggression : {0.8, 1.2}) {
    const Technique t = measure(GetParam(), aggression);
    EXPECT_LT(t.hairpin_mean_speed_m_s, 8.2) << aggression;
    EXPECT_GT(t.hairpin_peak_steer_rad, 0.3) << aggression;
    EXPECT_LT(t.hairpin_saturated, 0.4) << aggression;
    EXPECT_LT(t.hairpin_max_lateral_error_m, 1.5) << aggression;
  }
}

INSTANTIATE_TEST_SUITE_P(FsRulesLayouts, Driver, ::testing::Values(1U, 2U));

}  // namespace
}  // namespace velest::sim
