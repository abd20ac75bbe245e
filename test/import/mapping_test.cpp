// The mapping file: units and their dimensions, and every way a mapping can be
// wrong, each an error naming the mapping's line.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <numbers>

#include "import_test_util.hpp"

namespace {

using testing::HasSubstr;
using velest::import::find_unit;
using velest::import::parse_mapping;
using velest::import::testing::error_of;

constexpr const char* kHead = "[csv]\ntime_column = \"t\"\ntime_unit = \"ms\"\n[signals]\n";

std::string mapping_error(const std::string& text) {
  return error_of([&] { (void)parse_mapping(text, "team.toml"); });
}

TEST(ImportUnits, ConversionsToSi) {
  EXPECT_DOUBLE_EQ(find_unit("g")->to_si, 9.80665);
  EXPECT_DOUBLE_EQ(find_unit("km/h")->to_si, 1.0 / 3.6);
  EXPECT_DOUBLE_EQ(find_unit("deg/s")->to_si, std::numbers::pi / 180.0);
  EXPECT_DOUBLE_EQ(find_unit("rpm")->to_si, std::numbers::pi / 30.0);
  EXPECT_DOUBLE_EQ(find_unit("ms")->to_si, 1e-3);
  EXPECT_FALSE(find_unit("furlong/fortnight"));
}

TEST(ImportMapping, AGoodMappingKeepsTheFileOrder) {
  const auto m = parse_mapping(std::string{kHead} +
                                   "steering_angle = { column = \"Steer\", unit = \"deg\" }\n"
                                   "imu1_ax = { column = \"AccX\", unit = \"g\", scale = -1 }\n"
                                   "wheel_speed_rl = { column = \"n_rl\", unit = \"rpm\", at = \"motor\" }\n"
                                   "[reference]\nvy = { column = \"Vy\", unit = \"km/h\" }\n",
                               "team.toml");
  ASSERT_EQ(m.columns.size(), 4U);
  EXPECT_EQ(m.columns[0].column, "Steer");
  EXPECT_EQ(m.columns[1].scale, -1.0);
  EXPECT_TRUE(m.columns[2].at_motor);
  EXPECT_EQ(m.columns[3].target, velest::import::Target::kReference);
  EXPECT_EQ(m.columns[2].line, 7U);
  EXPECT_EQ(m.time_unit.name, "ms");
}

TEST(ImportMapping, UnitOfAnotherDimensionNamesLineColumnAndDimensions) {
  const auto e = mapping_error(std::string{kHead} + "imu1_ax = { column = \"AccX\", unit = \"km/h\" }\n");
  EXPECT_THAT(e, HasSubstr("team.toml:5:"));
  EXPECT_THAT(e, HasSubstr("\"AccX\""));
  EXPECT_THAT(e, HasSubstr("speed"));
  EXPECT_THAT(e, HasSubstr("acceleration"));
}

TEST(ImportMapping, WheelSpeedMayBeASpeedButNotAnAngle) {
  EXPECT_EQ(mapping_error(std::string{kHead} + "wheel_speed_fl = { column = \"W\", unit = \"km/h\" }\n"), "");
  EXPECT_THAT(mapping_error(std::string{kHead} + "wheel_speed_fl = { column = \"W\", unit = \"deg\" }\n"),
              HasSubstr("team.toml:5:"));
}

TEST(ImportMapping, ReferenceUnitsAreChecked) {
  EXPECT_THAT(mapping_error(std::string{kHead} + "[reference]\nyaw_rate = { column = \"R\", unit = \"m/s\" }\n"),
              HasSubstr("team.toml:6:"));
}

// One column may feed several signals (one IMU at the CG as IMU1 and IMU2; a
// yaw rate as an input and as the reference), each with its own unit and scale.
TEST(ImportMapping, OneColumnMayFeedSeveralSignals) {
  const auto m = parse_mapping(std::string{kHead} +
                                   "imu1_yaw_rate = { column = \"R\", unit = \"deg/s\" }\n"
                                   "imu2_yaw_rate = { column = \"R\", unit = \"deg/s\", scale = -1 }\n"
                                   "[reference]\nyaw_rate = { column = \"R\", unit = \"deg/s\" }\n",
                               "team.toml");
  ASSERT_EQ(m.columns.size(), 3U);
  for (const auto& c : m.columns) {
    EXPECT_EQ(c.column, "R");
  }
}

// A steering-wheel angle column: steering_ratio turns it into velest's front
// road-wheel angle (positive left), and back on export.
TEST(ImportMapping, SteeringWheelAngleThroughTheSteeringRatio) {
  const auto m = parse_mapping(
      std::string{kHead} + "steering_angle = { column = \"SWA\", unit = \"deg\", steering_ratio = 15 }\n", "team.toml");
  ASSERT_EQ(m.columns.size(), 1U);
  const auto car = velest::import::testing::reference_car();
  const double rad = velest::import::to_velest(m.columns[0], car, 150.0);
  EXPECT_NEAR(rad, 10.0 * std::numbers::pi / 180.0, 1e-12);  // 150 deg at the wheel = 10 deg at the road wheels
  EXPECT_NEAR(velest::import::from_velest(m.columns[0], car, rad), 150.0, 1e-9);
  EXPECT_THAT(mapping_error(std::string{kHead} + "imu1_ax = { column = \"A\", unit = \"g\", steering_ratio = 15 }\n"),
              HasSubstr("team.toml:5: [signals].imu1_ax: steering_ratio is only for steering_angle"));
  EXPECT_THAT(
      mapping_error(std::string{kHead} + "steering_angle = { column = \"S\", unit = \"deg\", steering_ratio = 0.5 }\n"),
      HasSubstr("steering_ratio: steering-wheel degrees per road-wheel degree, 1 to 100"));
}

TEST(ImportMapping, BadMappingsNameTheirLine) {
  EXPECT_THAT(mapping_error(std::string{kHead} + "imu3_ax = { column = \"A\", unit = \"g\" }\n"),
              HasSubstr("team.toml:5: [signals].imu3_ax: velest has no signal of that name"));
  EXPECT_THAT(mapping_error(std::string{kHead} + "imu1_ax = { column = \"A\", unit = \"gee\" }\n"),
              HasSubstr("team.toml:5: [signals].imu1_ax: unknown unit \"gee\""));
  EXPECT_THAT(mapping_error(std::string{kHead} + "imu1_ax = { unit = \"g\" }\n"), HasSubstr("column = "));
  EXPECT_THAT(mapping_error(std::string{kHead} + "imu1_ax = { column = \"A\" }\n"), HasSubstr("unit = "));
  EXPECT_THAT(mapping_error(std::string{kHead} + "imu1_ax = { column = \"A\", unit = \"g\", gain = 2 }\n"),
              HasSubstr("unknown key \"gain\""));
  EXPECT_THAT(
      mapping_error(std::string{kHead} + "steering_angle = { column = \"S\", unit = \"deg\", at = \"motor\" }\n"),
      HasSubstr("only for wheel speeds and torques"));
  EXPECT_THAT(mapping_error(
                  "[csv]\ntime_column = \"t\"\nrate_hz = 100\n[signals]\nimu1_ax = { column = \"A\", unit = \"g\" }\n"),
              HasSubstr("exactly one of time_column"));
  EXPECT_THAT(mapping_error("[csv]\ntime_unit = \"kg\"\n"), HasSubstr("team.toml:2:"));
  EXPECT_THAT(mapping_error("[csv]\nrate_hz = 100\n[sensors]\n"), HasSubstr("team.toml:3: unknown table [sensors]"));
  EXPECT_THAT(mapping_error("[csv]\nrate_hz = 100\n[signals]\nimu1_ax = { column = \"A\", unit = \"g\" \n"),
              HasSubstr("team.toml:4:"));  // TOML syntax
}

}  // namespace

// The velocity sensors are network signals (nn/features.hpp) but map under
// [reference_sensors] only, where the reference pipeline finds them too.
TEST(ImportMapping, AVelocitySensorUnderSignalsPointsToReferenceSensors) {
  EXPECT_THAT(mapping_error(std::string{kHead} + "gnss_vx = { column = \"Vx\", unit = \"km/h\" }\n"),
              HasSubstr("team.toml:5: [signals].gnss_vx: a velocity sensor is mapped under [reference_sensors]"));
  const auto m = parse_mapping(std::string{kHead} + "imu1_ax = { column = \"AccX\", unit = \"g\" }\n" +
                                   "[reference_sensors]\ngnss_vx = { column = \"Vx\", unit = \"km/h\" }\n",
                               "team.toml");
  ASSERT_EQ(m.columns.size(), 2U);
  EXPECT_EQ(m.columns[1].target, velest::import::Target::kRefSensor);
}
