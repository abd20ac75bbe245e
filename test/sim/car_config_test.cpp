// The simulator's true car has exactly the geometry the ECU is configured with.
#include <gtest/gtest.h>

#include <toml++/toml.h>
#include <cstdlib>
#include <string>

#include "test_paths.hpp"
#include "velest/sim/car.hpp"
#include "velest/sim/sensors.hpp"

namespace velest::sim {
namespace {

toml::table load() { return toml::parse_file(velest::test::source_path("app/config/fs-car.toml")); }

double at(const toml::table& t, const char* key, std::size_t i) {
  const auto* arr = t["vehicle"][key].as_array();
  if (arr == nullptr || i >= arr->size()) {
    ADD_FAILURE() << "missing [vehicle] " << key << "[" << i << "]";
    return 0.0;
  }
  return (*arr)[i].value<double>().value_or(-1e9);
}

void expect_point(const toml::table& t, const char* key, Point2 p) {
  EXPECT_DOUBLE_EQ(at(t, key, 0), p.x_m) << key;
  EXPECT_DOUBLE_EQ(at(t, key, 1), p.y_m) << key;
}

TEST(CarConfig, GeometryEqualsTheEcuConfiguration) {
  const toml::table t = load();
  expect_point(t, "wheel_fl_m", kDefaultCar.wheel_pos[kFL]);
  expect_point(t, "wheel_fr_m", kDefaultCar.wheel_pos[kFR]);
  expect_point(t, "wheel_rl_m", kDefaultCar.wheel_pos[kRL]);
  expect_point(t, "wheel_rr_m", kDefaultCar.wheel_pos[kRR]);
  for (std::size_t i = 0; i < kWheels; ++i) {
    EXPECT_DOUBLE_EQ(at(t, "wheel_radius_m", i), kDefaultCar.wheel_radius_m[i]);
  }
  EXPECT_DOUBLE_EQ(t["vehicle"]["gear_ratio"].value<double>().value_or(-1.0), kDefaultCar.gear_ratio);
  expect_point(t, "imu1_m", kDefaultCar.imu1_pos);
  expect_point(t, "imu2_m", kDefaultCar.imu2_pos);
  expect_point(t, "optical_m", kDefaultCar.optical_pos);
  expect_point(t, "gnss_m", kDefaultCar.gnss_pos);
}

// The IMUs' latencies the MKF is configured with ([mkf] imuN_latency_ms) are the simulated IMUs'.
TEST(CarConfig, ImuLatenciesEqualTheEcuConfiguration) {
  const toml::table t = load();
  EXPECT_DOUBLE_EQ(t["mkf"]["imu1_latency_ms"].value<double>().value_or(-1.0), 1e3 * kDefaultSensors.imu1.latency_s);
  EXPECT_DOUBLE_EQ(t["mkf"]["imu2_latency_ms"].value<double>().value_or(-1.0), 1e3 * kDefaultSensors.imu2.latency_s);
}

TEST(CarConfig, DerivedGeometry) {
  EXPECT_DOUBLE_EQ(kDefaultCar.wheelbase_m(), 1.53);
  EXPECT_DOUBLE_EQ(kDefaultCar.track_m(), 1.2);
}

}  // namespace
}  // namespace velest::sim
