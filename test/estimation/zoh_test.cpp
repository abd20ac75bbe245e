#include "velest/estimation/zoh.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "velest/platform/alloc_counter.hpp"

namespace ve = velest::estimation;
using ve::TimeNs;

namespace {
constexpr TimeNs kMs = 1'000'000;
}

TEST(Zoh, NeverReceivedChannelsReportNever) {
  ve::ZeroOrderHold z;
  const ve::ZohFrame& f = z.tick(5 * kMs);
  EXPECT_EQ(f.t_ns, 5 * kMs);
  EXPECT_FALSE(f.imu[0].valid());
  EXPECT_EQ(f.imu[0].age_ns, ve::kNeverNs);
  EXPECT_FALSE(f.wheel[3].fresh());
  EXPECT_FALSE(f.steering.valid());
}

TEST(Zoh, HoldsLatestSampleAndTracksAge) {
  ve::ZeroOrderHold z;
  EXPECT_TRUE(z.push(ve::ImuSample{1 * kMs, ve::ImuId::kImu2, 1.0, 2.0, 0.3}));
  EXPECT_TRUE(z.push(ve::ImuSample{3 * kMs, ve::ImuId::kImu2, 1.5, 2.5, 0.4}));
  EXPECT_TRUE(z.push(ve::WheelSample{2 * kMs, ve::Wheel::kRL, 40.0, 12.0}));
  const ve::ZohFrame& f = z.tick(5 * kMs);
  EXPECT_DOUBLE_EQ(f.imu[1].value.ax_m_s2, 1.5);
  EXPECT_DOUBLE_EQ(f.imu[1].value.yaw_rate_rad_s, 0.4);
  EXPECT_EQ(f.imu[1].age_ns, 2 * kMs);
  EXPECT_EQ(f.imu[1].new_samples, 2U);
  EXPECT_EQ(f.imu[1].count, 2U);
  EXPECT_FALSE(f.imu[0].valid());
  EXPECT_DOUBLE_EQ(f.wheel[2].value.omega_rad_s, 40.0);
  EXPECT_DOUBLE_EQ(f.wheel[2].value.torque_nm, 12.0);
  EXPECT_EQ(f.wheel[2].age_ns, 3 * kMs);

  // Next tick: nothing new, values held, age grows, not fresh.
  const ve::ZohFrame& g = z.tick(10 * kMs);
  EXPECT_DOUBLE_EQ(g.imu[1].value.ax_m_s2, 1.5);
  EXPECT_EQ(g.imu[1].age_ns, 7 * kMs);
  EXPECT_FALSE(g.imu[1].fresh());
  EXPECT_TRUE(g.imu[1].valid());
  EXPECT_EQ(z.stats().accepted, 3U);
  EXPECT_EQ(z.stats().ticks, 2U);
}

TEST(Zoh, RejectsNonFiniteAndKeepsPreviousValue) {
  ve::ZeroOrderHold z;
  ASSERT_TRUE(z.push(ve::SteeringSample{1 * kMs, 0.1}));
  EXPECT_FALSE(z.push(ve::SteeringSample{2 * kMs, std::numeric_limits<double>::quiet_NaN()}));
  EXPECT_FALSE(z.push(ve::ImuSample{2 * kMs, ve::ImuId::kImu1, 0.0, std::numeric_limits<double>::infinity(), 0.0}));
  EXPECT_FALSE(z.push(ve::WheelSample{2 * kMs, ve::Wheel::kFL, 1.0, std::nan("")}));
  EXPECT_FALSE(
      z.push(ve::VelocitySample{2 * kMs, ve::VelocitySource::kGnss, -std::numeric_limits<double>::infinity(), 0}));
  const ve::ZohFrame& f = z.tick(5 * kMs);
  EXPECT_DOUBLE_EQ(f.steering.value.delta_rad, 0.1);
  EXPECT_EQ(f.steering.age_ns, 4 * kMs);
  EXPECT_FALSE(f.imu[0].valid());
  EXPECT_FALSE(f.wheel[0].valid());
  EXPECT_FALSE(f.velocity[1].valid());
  EXPECT_EQ(z.stats().rejected_nonfinite, 4U);
}

TEST(Zoh, RejectsOutOfOrderPerChannel) {
  ve::ZeroOrderHold z;
  ASSERT_TRUE(z.push(ve::WheelSample{4 * kMs, ve::Wheel::kFR, 10.0, 0.0}));
  EXPECT_FALSE(z.push(ve::WheelSample{3 * kMs, ve::Wheel::kFR, 11.0, 0.0}));
  EXPECT_TRUE(z.push(ve::WheelSample{4 * kMs, ve::Wheel::kFR, 12.0, 0.0}));  // same stamp: accepted
  EXPECT_TRUE(z.push(ve::WheelSample{1 * kMs, ve::Wheel::kRR, 9.0, 0.0}));   // other channel: independent
  const ve::ZohFrame& f = z.tick(5 * kMs);
  EXPECT_DOUBLE_EQ(f.wheel[1].value.omega_rad_s, 12.0);
  EXPECT_EQ(z.stats().rejected_out_of_order, 1U);
}

TEST(Zoh, FutureStampedSampleHasAgeZeroAndIsCounted) {
  ve::ZeroOrderHold z;
  ASSERT_TRUE(z.push(ve::VelocitySample{6 * kMs, ve::VelocitySource::kOptical, 3.0, 0.1}));
  const ve::ZohFrame& f = z.tick(5 * kMs);
  EXPECT_EQ(f.velocity[0].age_ns, 0);
  EXPECT_EQ(z.stats().future_stamped, 1U);
}

TEST(Zoh, ResetForgetsEverything) {
  ve::ZeroOrderHold z;
  z.push(ve::SteeringSample{1 * kMs, 0.1});
  z.tick(5 * kMs);
  z.reset();
  EXPECT_FALSE(z.tick(10 * kMs).steering.valid());
  EXPECT_EQ(z.stats().accepted, 0U);
}

// first_t_ns: the first accepted sample's stamp (a rejected one does not count), kept while later ones arrive, and
// new after reset().
TEST(Zoh, RemembersEachChannelsFirstSample) {
  ve::ZeroOrderHold z;
  EXPECT_FALSE(z.push(ve::WheelSample{1 * kMs, ve::Wheel::kRL, std::nan(""), 0.0}));
  ASSERT_TRUE(z.push(ve::WheelSample{2 * kMs, ve::Wheel::kRL, 40.0, 12.0}));
  ASSERT_TRUE(z.push(ve::WheelSample{4 * kMs, ve::Wheel::kRL, 41.0, 12.0}));
  EXPECT_EQ(z.tick(5 * kMs).wheel[2].first_t_ns, 2 * kMs);
  ASSERT_TRUE(z.push(ve::WheelSample{9 * kMs, ve::Wheel::kRL, 42.0, 12.0}));
  const ve::ZohFrame& f = z.tick(10 * kMs);
  EXPECT_EQ(f.wheel[2].first_t_ns, 2 * kMs);
  EXPECT_EQ(f.wheel[2].sample_t_ns, 9 * kMs);
  EXPECT_EQ(f.wheel[3].first_t_ns, 0);
  z.reset();
  ASSERT_TRUE(z.push(ve::WheelSample{20 * kMs, ve::Wheel::kRL, 43.0, 12.0}));
  EXPECT_EQ(z.tick(25 * kMs).wheel[2].first_t_ns, 20 * kMs);
}

TEST(Zoh, PushAndTickDoNotAllocate) {
  ASSERT_TRUE(velest::platform::alloc_counter_linked());
  ve::ZeroOrderHold z;
  velest::platform::AllocationCounter c;
  for (TimeNs t = 0; t < 1000 * kMs; t += kMs) {
    z.push(ve::ImuSample{t, ve::ImuId::kImu1, 0.1, 0.2, 0.3});
    z.push(ve::WheelSample{t, ve::Wheel::kRR, 1.0, 2.0});
    z.push(ve::SteeringSample{t, 0.01});
    z.push(ve::VelocitySample{t, ve::VelocitySource::kGnss, 1.0, 0.0});
    if (t % (5 * kMs) == 0) {
      (void)z.tick(t);
    }
  }
  EXPECT_EQ(c.count(), 0U);
}
