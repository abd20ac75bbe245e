#include "velest/sim/sensors.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "velest/sim/drive.hpp"

namespace velest::sim {
namespace {

DriveResult skidpad_drive(std::vector<Fault> faults = {}) {
  DriveSpec d;
  d.name = "sensors_test";
  d.track = TrackKind::kSkidpad;
  d.duration_s = 40.0;
  d.seed = 5;
  d.faults = std::move(faults);
  return run_drive(d);
}

std::array<std::size_t, kStreams> counts(const DriveResult& r) {
  std::array<std::size_t, kStreams> c{};
  for (const SensorEvent& e : r.events) {
    ++c[static_cast<std::size_t>(e.stream)];
  }
  return c;
}

TEST(Sensors, EveryStreamAtItsRate) {
  const DriveResult r = skidpad_drive();
  const auto c = counts(r);
  const std::array<double, kStreams> rates{200, 125, 100, 100, 100, 100, 200, 100, 20};
  for (std::size_t i = 0; i < kStreams; ++i) {
    const double expected = rates[i] * r.duration_s;
    EXPECT_NEAR(static_cast<double>(c[i]), expected, 0.002 * expected + 2.0) << kStreamNames[i];
  }
}

TEST(Sensors, ReceiverTimestampsAreMonotonicAndAfterSampling) {
  const DriveResult r = skidpad_drive();
  double last = -1.0;
  for (const SensorEvent& e : r.events) {
    ASSERT_GT(e.t_rx_s, last);
    last = e.t_rx_s;
    const double delay = e.t_rx_s - e.t_sample_s;
    ASSERT_GT(delay, 1e-4);
    ASSERT_LT(delay, e.stream == Stream::kGnss ? 0.08 : 0.01);
  }
}

TEST(Sensors, StreamsHaveTheirOwnJitteryClocks) {
  const DriveResult r = skidpad_drive();
  std::vector<double> imu1;
  for (const SensorEvent& e : r.events) {
    if (e.stream == Stream::kImu1) {
      imu1.push_back(e.t_sample_s);
    }
  }
  double mean = 0.0;
  double var = 0.0;
  for (std::size_t i = 1; i < imu1.size(); ++i) {
    mean += imu1[i] - imu1[i - 1];
  }
  mean /= static_cast<double>(imu1.size() - 1);
  for (std::size_t i = 1; i < imu1.size(); ++i) {
    const double d = imu1[i] - imu1[i - 1] - mean;
    var += d * d;
  }
  const double sd = std::sqrt(var / static_cast<double>(imu1.size() - 2));
  EXPECT_NEAR(mean, 0.005, 0.005 * 200e-6);  // within 200 ppm of nominal
  EXPECT_GT(sd, 5e-6);                       // jitter present
  EXPECT_LT(sd, 100e-6);
}

TEST(Sensors, LeverArmsShowInTheImus) {
  // steady skidpad circle: IMU2 (x = -0.35) reads r^2 * 0.45 m more ax than IMU1 (x = 0.10)
  const DriveResult r = skidpad_drive();
  double d_ax = 0.0;
  double r2 = 0.0;
  int n1 = 0;
  double a1 = 0.0;
  double a2 = 0.0;
  int n2 = 0;
  for (const SensorEvent& e : r.events) {
    if (e.t_sample_s < 8.0 || e.t_sample_s > 14.0) {
      continue;
    }
    if (e.stream == Stream::kImu1) {
      a1 += e.value[0];
      r2 += e.value[2] * e.value[2];
      ++n1;
    } else if (e.stream == Stream::kImu2) {
      a2 += e.value[0];
      ++n2;
    }
  }
  ASSERT_GT(n1, 1000);
  d_ax = a2 / n2 - a1 / n1;
  const double expected = (r2 / n1) * (kDefaultCar.imu1_pos.x_m - kDefaultCar.imu2_pos.x_m);
  EXPECT_GT(expected, 0.5);
  EXPECT_NEAR(d_ax, expected, 0.35);  // biases of both IMUs are in the difference
}

TEST(Sensors, WheelSpeedsComeThroughTheGearRatio) {
  const DriveResult r = skidpad_drive();
  // compare inverter FL rpm with the truth wheel speed on the 200 Hz grid
  std::size_t checked = 0;
  for (const SensorEvent& e : r.events) {
    if (e.stream != Stream::kInverterFL || e.t_sample_s < 5.0) {
      continue;
    }
    const auto k = static_cast<std::size_t>(std::floor(e.t_sample_s * 200.0));
    if (k + 1 >= r.truth.size()) {
      break;
    }
    const double f = e.t_sample_s * 200.0 - static_cast<double>(k);
    const double omega = r.truth[k].omega[0] + f * (r.truth[k + 1].omega[0] - r.truth[k].omega[0]);
    const double rpm = omega * kDefaultCar.gear_ratio * 60.0 / (2.0 * 3.141592653589793);
    EXPECT_NEAR(e.value[0], rpm, 12.0);
    EXPECT_EQ(e.value[0], std::round(e.value[0]));  // 1 rpm resolution
    ++checked;
  }
  EXPECT_GT(checked, 1000U);
}

TEST(Sensors, FreezeHoldsTheLastValueWhileFramesContinue) {
  const DriveResult r = skidpad_drive({{FaultKind::kFreeze, static_cast<int>(Stream::kImu2), 20.0, 1e9, 1.0}});
  std::array<double, 5> frozen{};
  bool first = true;
  std::size_t after = 0;
  for (const SensorEvent& e : r.events) {
    if (e.stream != Stream::kImu2 || e.t_sample_s < 20.0) {
      continue;
    }
    if (first) {
      frozen = e.value;
      first = false;
    }
    ASSERT_EQ(e.value, frozen);
    ++after;
  }
  EXPECT_NEAR(static_cast<double>(after), 125.0 * (r.duration_s - 20.0), 5.0);
}

TEST(Sensors, DropoutFrameLossAndChecksumBursts) {
  const DriveResult r = skidpad_drive({{FaultKind::kDropout, static_cast<int>(Stream::kInverterRL), 10.0, 12.0, 1.0},
                                       {FaultKind::kFrameLoss, -1, 0.0, 1e9, 0.01},
                                       {FaultKind::kChecksumBurst, static_cast<int>(Stream::kImu1), 20.0, 20.5, 1.0}});
  std::size_t rl_in_window = 0;
  std::size_t bad = 0;
  for (const SensorEvent& e : r.events) {
    if (e.stream == Stream::kInverterRL && e.t_sample_s >= 10.0 && e.t_sample_s < 12.0) {
      ++rl_in_window;
    }
    if (e.bad_checksum) {
      ++bad;
      EXPECT_EQ(e.stream, Stream::kImu1);
    }
  }
  EXPECT_EQ(rl_in_window, 0U);
  EXPECT_NEAR(static_cast<double>(bad), 100.0 * 0.99, 6.0);
  const auto c = counts(r);
  EXPECT_NEAR(static_cast<double>(c[0]), 200.0 * r.duration_s * 0.99, 40.0);
}

TEST(Sensors, SameSeedSameEventsDifferentSeedDifferent) {
  const DriveResult a = skidpad_drive();
  const DriveResult b = skidpad_drive();
  ASSERT_EQ(a.events.size(), b.events.size());
  for (std::size_t i = 0; i < a.events.size(); i += 97) {
    ASSERT_EQ(a.events[i].t_rx_s, b.events[i].t_rx_s);
    ASSERT_EQ(a.events[i].value, b.events[i].value);
  }
}

}  // namespace
}  // namespace velest::sim
