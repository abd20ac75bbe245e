// The wheels' relative radii (wheel_radius.hpp): what a sample must be to be taken, how the scales
// follow the samples, and that only the radii's ratios are learnt.
#include "velest/estimation/wheel_radius.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <random>

namespace es = velest::estimation;

namespace {

constexpr double kDt = 0.005;
using Speeds = std::array<double, es::kNumWheels>;

// Readings at 20 m/s of wheels whose radii are `radius_scale` times the car file's, with relative noise
// `noise`: a larger wheel turns slower, so with the car file's radius it reads 20 / radius_scale.
Speeds readings(const Speeds& radius_scale, double noise, std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, noise);
  Speeds r{};
  for (std::size_t i = 0; i < es::kNumWheels; ++i) {
    r[i] = 20.0 / radius_scale[i] * (1.0 + n(rng));
  }
  return r;
}

constexpr Speeds kExpected{{20.0, 20.0, 20.0, 20.0}};

}  // namespace

TEST(WheelRadius, LearnsTheRadiiRelativeToTheirMean) {
  // Front wheels 1.5 % small, rear 0.5 % and 1 % large: relative to the four's mean (1.0 - 0.0), as the
  // readings show them: a wheel's scale is its reading relative to the others', 1 / its radius scale
  // over the mean of those.
  const Speeds radius{{0.985, 0.985, 1.005, 1.010}};
  double mean_inv = 0.0;
  for (const double r : radius) {
    mean_inv += 0.25 / r;
  }
  es::WheelRadiusEstimate est{};
  std::mt19937 rng(7);
  for (int k = 0; k < 4000; ++k) {  // 20 s of sampled time, 0.2 % noise per reading
    ASSERT_TRUE(est.observe(readings(radius, 0.002, rng), kExpected, kDt));
  }
  double mean_scale = 0.0;
  for (std::size_t i = 0; i < es::kNumWheels; ++i) {
    EXPECT_NEAR(est.scale(i), 1.0 / radius[i] / mean_inv, 2e-4) << "wheel " << i;
    mean_scale += 0.25 * est.scale(i);
  }
  EXPECT_NEAR(mean_scale, 1.0, 1e-9);  // the speed's own scale is not learnt
  EXPECT_EQ(est.samples(), 4000U);
}

TEST(WheelRadius, TheFirstSampleSetsTheScalesAndLaterOnesAverage) {
  es::WheelRadiusEstimate est{};
  const Speeds first{{20.2, 20.2, 19.8, 19.8}};
  ASSERT_TRUE(est.observe(first, kExpected, kDt));
  EXPECT_NEAR(est.scale(0), 1.01, 1e-12);
  EXPECT_NEAR(est.scale(2), 0.99, 1e-12);
  // Until tau_s of samples the scales are the samples' plain mean: a second, opposite sample cancels it.
  const Speeds second{{19.8, 19.8, 20.2, 20.2}};
  ASSERT_TRUE(est.observe(second, kExpected, kDt));
  EXPECT_NEAR(est.scale(0), 1.0, 1e-12);
  EXPECT_NEAR(est.scale(2), 1.0, 1e-12);
}

TEST(WheelRadius, AfterTauItFollowsAChangeWithThatTimeConstant) {
  es::WheelRadiusConfig c;
  c.tau_s = 2.0;
  es::WheelRadiusEstimate est{c};
  const Speeds before{{20.0, 20.0, 20.0, 20.0}};
  for (int k = 0; k < 2000; ++k) {  // 10 s: well past the plain mean's tau_s / dt = 400 samples
    ASSERT_TRUE(est.observe(before, kExpected, kDt));
  }
  // A tyre change on the front left: from now on it reads 2 % fast (its mean-relative scale 1.015).
  const Speeds after{{20.4, 20.0, 20.0, 20.0}};
  for (int k = 0; k < 400; ++k) {  // one time constant of sampled time
    ASSERT_TRUE(est.observe(after, kExpected, kDt));
  }
  const double target = 20.4 / 20.1;
  const double moved = (est.scale(0) - 1.0) / (target - 1.0);
  EXPECT_NEAR(moved, 1.0 - std::exp(-1.0), 0.01);
}

TEST(WheelRadius, ASampleWithAWheelFarFromTheOthersIsNotTaken) {
  es::WheelRadiusEstimate est{};
  ASSERT_TRUE(est.observe({{20.1, 20.1, 19.9, 19.9}}, kExpected, kDt));
  const auto scales = est.scales();
  // One wheel spinning 6 % faster than the others (more than max_rel 0.04 from their mean): not a radius.
  EXPECT_FALSE(est.observe({{21.2, 20.0, 20.0, 20.0}}, kExpected, kDt));
  EXPECT_EQ(est.scales(), scales);
  EXPECT_EQ(est.samples(), 1U);
}

TEST(WheelRadius, BadInputsAreNotTaken) {
  es::WheelRadiusEstimate est{};
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(est.observe({{nan, 20.0, 20.0, 20.0}}, kExpected, kDt));
  EXPECT_FALSE(est.observe({{inf, 20.0, 20.0, 20.0}}, kExpected, kDt));
  EXPECT_FALSE(est.observe(kExpected, {{20.0, 0.0, 20.0, 20.0}}, kDt));  // the state gives a wheel no speed
  EXPECT_FALSE(est.observe(kExpected, {{20.0, 20.0, nan, 20.0}}, kDt));
  EXPECT_FALSE(est.observe({{-20.0, -20.0, -20.0, -20.0}}, kExpected, kDt));  // rolling backwards
  EXPECT_FALSE(est.observe(kExpected, kExpected, 0.0));
  EXPECT_FALSE(est.observe(kExpected, kExpected, nan));
  EXPECT_EQ(est.samples(), 0U);
  for (const double s : est.scales()) {
    EXPECT_EQ(s, 1.0);
  }
}

TEST(WheelRadius, TauZeroIsOffAndResetForgets) {
  es::WheelRadiusConfig off;
  off.tau_s = 0.0;
  es::WheelRadiusEstimate none{off};
  EXPECT_FALSE(none.observe({{20.2, 20.2, 19.8, 19.8}}, kExpected, kDt));
  EXPECT_EQ(none.scale(0), 1.0);

  es::WheelRadiusEstimate est{};
  ASSERT_TRUE(est.observe({{20.2, 20.2, 19.8, 19.8}}, kExpected, kDt));
  est.reset();
  EXPECT_EQ(est.samples(), 0U);
  EXPECT_EQ(est.scale(0), 1.0);
}

TEST(WheelRadius, TheSpeedScaleStdIsThePriorsUntilSamplesThenTheLearntSpreads) {
  es::WheelRadiusConfig c;
  c.prior_rel = 0.01;
  c.prior_s = 0.5;
  c.common_rel = 0.0;
  es::WheelRadiusEstimate est{c};
  // Nothing sampled: each wheel off by 1 % (1 std), their mean by half of it.
  EXPECT_NEAR(est.speed_scale_std(), 0.005, 1e-12);

  // Wheels 1.2 % apart around their mean (scales 1 +- 0.012 alternately: spread^2 = 4 * 0.012^2 / 3),
  // noise-free: after prior_s of samples the std is the spread's alone.
  const Speeds radius{{1.0 / 1.012, 1.0 / 0.988, 1.0 / 1.012, 1.0 / 0.988}};
  std::mt19937 rng{3};
  const int half = static_cast<int>(std::lround(0.5 * c.prior_s / kDt));
  for (int k = 0; k < half; ++k) {
    ASSERT_TRUE(est.observe(readings(radius, 0.0, rng), kExpected, kDt));
  }
  const double spread2 = 4.0 * 0.012 * 0.012 / 3.0;
  // Half way: the mean of the two variances.
  EXPECT_NEAR(est.speed_scale_std(), std::sqrt((0.5 * spread2 + 0.5 * 1e-4) / 4.0), 1e-6);
  for (int k = 0; k < half; ++k) {
    ASSERT_TRUE(est.observe(readings(radius, 0.0, rng), kExpected, kDt));
  }
  EXPECT_NEAR(est.sampled_s(), c.prior_s, 1e-9);
  const double learnt = std::sqrt(spread2 / 4.0);
  EXPECT_NEAR(est.speed_scale_std(), learnt, 1e-6);

  // A common error adds in quadrature; learning off leaves the prior; reset forgets the samples.
  c.common_rel = 0.004;
  es::WheelRadiusEstimate common{c};
  EXPECT_NEAR(common.speed_scale_std(), std::sqrt(0.004 * 0.004 + 0.005 * 0.005), 1e-12);
  c.tau_s = 0.0;
  c.common_rel = 0.0;
  es::WheelRadiusEstimate off{c};
  EXPECT_NEAR(off.speed_scale_std(), 0.005, 1e-12);
  est.reset();
  EXPECT_EQ(est.sampled_s(), 0.0);
  EXPECT_NEAR(est.speed_scale_std(), 0.005, 1e-12);
}
