// The steering sensor's offset (steering_offset.hpp): which samples are taken, that the fit finds the offset
// and the understeer gradient a car's linear-range driving shows, how the prior gives way, and the bounds.
#include "velest/estimation/steering_offset.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

namespace es = velest::estimation;

namespace {

constexpr double kDt = 0.005;
constexpr double kWheelbase = 1.53;

// A car in its linear range at speed v and lateral acceleration ay, understeer gradient k (rad per m/s^2),
// with a steering sensor reading `offset` too much and `noise` of noise: the yaw rate ay / v, and the
// measured angle the kinematic one plus k ay plus the offset.
struct Sample {
  double delta, r, v, ay;
};
Sample corner(double v, double ay, double k, double offset, double noise, std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, noise);
  const double r = ay / v;
  return {kWheelbase * r / v + k * ay + offset + n(rng), r, v, ay};
}

bool observe(es::SteeringOffsetEstimate& est, const Sample& s) {
  return est.observe(s.delta, s.r, s.v, s.ay, kWheelbase, kDt);
}

}  // namespace

TEST(SteeringOffset, FindsTheOffsetAndTheUndersteerGradient) {
  // 0.4 deg too much, understeer 0.0006 rad per m/s^2; 30 s of mixed straights and gentle corners at 10-25 m/s
  // with 1 mrad of sensor noise.
  const double offset = 0.007;
  const double k = 0.0006;
  es::SteeringOffsetEstimate est{};
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> speed(10.0, 25.0);
  std::uniform_real_distribution<double> lateral(-2.9, 2.9);
  for (int i = 0; i < 6000; ++i) {
    ASSERT_TRUE(observe(est, corner(speed(rng), lateral(rng), k, offset, 0.001, rng)));
  }
  // The prior (2 s of samples at 0, against the 24 s that 30 s weigh at tau_s 60) holds the offset back by
  // about 2 / 26.
  EXPECT_NEAR(est.offset_rad(), offset, 0.1 * offset);
  EXPECT_NEAR(est.gradient_rad_per_m_s2(), k, 0.1 * k);
  EXPECT_EQ(est.samples(), 6000U);
  EXPECT_NEAR(est.sampled_s(), 30.0, 1e-9);
  // What the fit says the sensor reads (the frozen-sensor test's reference): the noiseless corner's angle.
  std::mt19937 quiet(4);
  for (const double v : {12.0, 20.0}) {
    for (const double ay : {-2.5, 0.0, 1.5}) {
      const Sample s = corner(v, ay, k, offset, 0.0, quiet);
      EXPECT_NEAR(est.predicted_angle_rad(s.r, s.v, s.ay, kWheelbase), s.delta, 0.1 * offset) << v << " " << ay;
    }
  }
  EXPECT_DOUBLE_EQ(es::SteeringOffsetEstimate::kinematic_rad(0.5, 10.0, kWheelbase), kWheelbase * 0.05);
}

TEST(SteeringOffset, StraightDrivingAloneGivesTheOffset) {
  // ay = 0 throughout: K is not observed (it stays at its prior, 0), the offset is the mean reading.
  es::SteeringOffsetEstimate est{};
  std::mt19937 rng(5);
  for (int i = 0; i < 4000; ++i) {
    ASSERT_TRUE(observe(est, corner(20.0, 0.0, 0.0006, -0.005, 0.001, rng)));
  }
  EXPECT_NEAR(est.offset_rad(), -0.005 * 20.0 / 22.0, 2e-4);  // 20 s of data, 2 s of prior at 0
  EXPECT_NEAR(est.gradient_rad_per_m_s2(), 0.0, 1e-12);
}

TEST(SteeringOffset, ThePriorGivesWayAsSamplesComeIn) {
  es::SteeringOffsetEstimate est{};
  EXPECT_EQ(est.offset_rad(), 0.0);  // before any sample: the sensor as it reads
  std::mt19937 rng(1);
  for (int i = 0; i < 400; ++i) {  // 2 s of samples: as much as the prior
    ASSERT_TRUE(observe(est, corner(15.0, 0.0, 0.0, 0.008, 0.0, rng)));
  }
  EXPECT_NEAR(est.offset_rad(), 0.004, 1e-4);  // half way (the exponential weighting, tau 60 s, aside)
}

TEST(SteeringOffset, TakesOnlyTheLinearRangeAboveTheLeastSpeed) {
  es::SteeringOffsetEstimate est{};
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(est.observe(0.01, 0.0, 7.9, 0.0, kWheelbase, kDt)) << "below min_speed_m_s";
  EXPECT_FALSE(est.observe(0.01, 0.4, 20.0, 3.1, kWheelbase, kDt)) << "beyond max_ay_m_s2";
  EXPECT_FALSE(est.observe(0.01, 0.4, 20.0, -3.1, kWheelbase, kDt)) << "beyond max_ay_m_s2, the other way";
  EXPECT_FALSE(est.observe(nan, 0.0, 20.0, 0.0, kWheelbase, kDt)) << "no angle";
  EXPECT_FALSE(est.observe(0.01, nan, 20.0, 0.0, kWheelbase, kDt)) << "no yaw rate";
  EXPECT_FALSE(est.observe(0.01, 0.0, nan, 0.0, kWheelbase, kDt)) << "no speed";
  EXPECT_FALSE(est.observe(0.01, 0.0, 20.0, nan, kWheelbase, kDt)) << "no lateral acceleration";
  EXPECT_FALSE(est.observe(0.01, 0.0, 20.0, 0.0, kWheelbase, 0.0)) << "no time";
  EXPECT_EQ(est.samples(), 0U);
  EXPECT_EQ(est.offset_rad(), 0.0);

  es::SteeringOffsetEstimate off{es::SteeringOffsetConfig{.tau_s = 0.0}};
  EXPECT_FALSE(off.observe(0.01, 0.0, 20.0, 0.0, kWheelbase, kDt)) << "tau_s = 0: learning off";
}

TEST(SteeringOffset, IsClampedAndResets) {
  es::SteeringOffsetEstimate est{};
  std::mt19937 rng(2);
  for (int i = 0; i < 4000; ++i) {  // a sensor 6 deg off: beyond what is estimated
    ASSERT_TRUE(observe(est, corner(20.0, 0.0, 0.0, 0.1, 0.0, rng)));
  }
  EXPECT_EQ(est.offset_rad(), est.config().max_abs_rad);
  est.reset();
  EXPECT_EQ(est.offset_rad(), 0.0);
  EXPECT_EQ(est.gradient_rad_per_m_s2(), 0.0);
  EXPECT_EQ(est.samples(), 0U);
  EXPECT_EQ(est.sampled_s(), 0.0);
}

TEST(SteeringOffset, FollowsASensorKnockedOffOverItsTimeConstant) {
  // 60 s at +0.005, then the sensor reads -0.005: after tau_s more of samples the estimate has come most of
  // the way (1 - 1/e of the step, plus what the first fit's weight has decayed by).
  es::SteeringOffsetEstimate est{};
  std::mt19937 rng(4);
  for (int i = 0; i < 12000; ++i) {
    ASSERT_TRUE(observe(est, corner(20.0, 0.0, 0.0, 0.005, 0.0, rng)));
  }
  EXPECT_NEAR(est.offset_rad(), 0.005, 3e-4);
  for (int i = 0; i < 12000; ++i) {
    ASSERT_TRUE(observe(est, corner(20.0, 0.0, 0.0, -0.005, 0.0, rng)));
  }
  EXPECT_LT(est.offset_rad(), 0.005 - (1.0 - std::exp(-1.0)) * 0.010 + 5e-4);
  EXPECT_GT(est.offset_rad(), -0.005);
}
