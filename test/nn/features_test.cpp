// The signal tables: names unique, lookups round-trip, the paper's 13.
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "velest/nn/features.hpp"

namespace velest::nn {
namespace {

TEST(Features, NamesAreUniqueAndRoundTrip) {
  std::set<std::string_view> seen;
  for (const auto& s : kSignals) {
    EXPECT_TRUE(seen.insert(s.name).second) << s.name;
    EXPECT_EQ(signal_from_name(s.name), s.signal);
    EXPECT_FALSE(s.unit.empty());
  }
  for (const auto& o : kOutputs) {
    EXPECT_TRUE(seen.insert(o.name).second) << o.name;
    EXPECT_EQ(output_from_name(o.name), o.output);
  }
  EXPECT_FALSE(signal_from_name("imu3_ax"));
  EXPECT_FALSE(output_from_name("vz"));
}

TEST(Features, PaperSetIsThirteenWithTheRearTorques) {
  static_assert(kPaperFeatures.size() == 13);
  std::set<Signal> s(kPaperFeatures.begin(), kPaperFeatures.end());
  EXPECT_EQ(s.size(), 13U);
  EXPECT_TRUE(s.contains(Signal::torque_rl) && s.contains(Signal::torque_rr));
  EXPECT_FALSE(s.contains(Signal::torque_fl) || s.contains(Signal::torque_fr));
}

TEST(Features, SignalSet) {
  SignalSet s;
  EXPECT_FALSE(s.contains(Signal::steering_angle));
  s.insert(Signal::steering_angle);
  EXPECT_TRUE(s.contains(Signal::steering_angle));
  EXPECT_FALSE(s.contains(Signal::imu1_ax));
  for (const Signal x : kAllSignals) {
    EXPECT_TRUE(SignalSet::all().contains(x));
  }
}

TEST(Features, MirrorImageNegatesLateralSignalsAndSwapsLeftAndRight) {
  SignalFrame f{};
  for (std::size_t i = 0; i < kSignalCount; ++i) {
    f[i] = static_cast<float>(i + 1);
  }
  const SignalFrame m = mirrored(f);
  EXPECT_EQ(m[index(Signal::imu1_ax)], f[index(Signal::imu1_ax)]);
  EXPECT_EQ(m[index(Signal::imu1_ay)], -f[index(Signal::imu1_ay)]);
  EXPECT_EQ(m[index(Signal::imu2_yaw_rate)], -f[index(Signal::imu2_yaw_rate)]);
  EXPECT_EQ(m[index(Signal::steering_angle)], -f[index(Signal::steering_angle)]);
  EXPECT_EQ(m[index(Signal::wheel_speed_fl)], f[index(Signal::wheel_speed_fr)]);
  EXPECT_EQ(m[index(Signal::wheel_speed_rr)], f[index(Signal::wheel_speed_rl)]);
  EXPECT_EQ(m[index(Signal::torque_rl)], f[index(Signal::torque_rr)]);
  EXPECT_EQ(m[index(Signal::optical_vy)], -f[index(Signal::optical_vy)]);
  EXPECT_EQ(m[index(Signal::gnss_vx)], f[index(Signal::gnss_vx)]);
  EXPECT_EQ(mirrored(m), f);
  EXPECT_EQ(mirror_sign(Output::vx), 1.0F);
  EXPECT_EQ(mirror_sign(Output::vy), -1.0F);
  EXPECT_EQ(mirror_sign(Output::yaw_rate), -1.0F);
  EXPECT_EQ(mirror_sign(Output::ax), 1.0F);
  EXPECT_EQ(mirror_sign(Output::ay), -1.0F);
}

}  // namespace
}  // namespace velest::nn
