// The bus-to-estimator conversion: units, gear ratio, wheel order, and the
// network's signal frame.
#include "velest/app/frontend.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "velest/app/car.hpp"
#include "velest/drivers/codec.hpp"
#include "velest/platform/alloc_counter.hpp"

namespace {

using velest::app::CarConfig;
using velest::app::InputKind;
using velest::app::SensorFrontend;
namespace drv = velest::drivers;
namespace est = velest::estimation;
namespace nn = velest::nn;

CarConfig reference_car() {
  auto r = velest::app::ConfigReader::from_file(velest::app::default_car_file());
  CarConfig car = velest::app::read_car(r);
  r.reject_unread({"vehicle"});
  EXPECT_TRUE(r.ok()) << (r.errors().empty() ? "" : r.errors().front());
  return car;
}

// Through the real codec, as on the bus: encode, decode, convert.
drv::Message over_the_bus(const auto& msg) {
  drv::Decoder dec;
  const auto r = dec.decode(drv::encode(msg, 1));
  EXPECT_TRUE(r.ok()) << drv::to_string(r.status);
  return r.message;
}

}  // namespace

TEST(CarConfig, ReferenceFileMatchesTheEstimatorDefaults) {
  const CarConfig car = reference_car();
  const est::VehicleGeometry defaults{};
  for (std::size_t w = 0; w < est::kNumWheels; ++w) {
    EXPECT_DOUBLE_EQ(car.geometry.wheel_m[w].x, defaults.wheel_m[w].x) << w;
    EXPECT_DOUBLE_EQ(car.geometry.wheel_m[w].y, defaults.wheel_m[w].y) << w;
    EXPECT_DOUBLE_EQ(car.geometry.wheel_radius_m[w], defaults.wheel_radius_m[w]) << w;
  }
  for (std::size_t i = 0; i < est::kNumImus; ++i) {
    EXPECT_DOUBLE_EQ(car.geometry.imu_m[i].x, defaults.imu_m[i].x);
    EXPECT_DOUBLE_EQ(car.geometry.imu_m[i].y, defaults.imu_m[i].y);
  }
  EXPECT_GT(car.gear_ratio, 1.0);
}

TEST(CarConfig, BadGeometryIsNamed) {
  auto r = velest::app::ConfigReader::from_string(R"(
[vehicle]
name = "x"
wheel_fl_m = [-0.765, 0.6]
wheel_fr_m = [0.765, -0.6]
wheel_rl_m = [0.765, 0.6]
wheel_rr_m = [-0.765, -0.6]
wheel_radius_m = [0.231, 0.231, 0.231]
gear_ratio = 14.0
imu1_m = [0.1, 0.0]
imu2_m = [0.1, 0.0]
optical_m = [1.0, 0.0]
)",
                                                  "car.toml");
  (void)velest::app::read_car(r);
  ASSERT_EQ(r.errors().size(), 2u);
  EXPECT_NE(r.errors()[0].find("[vehicle].wheel_radius_m: expected an array of 4 numbers"), std::string::npos);
  EXPECT_NE(r.errors()[1].find("[vehicle].gnss_m: missing"), std::string::npos);
}

TEST(SensorFrontend, ConvertsInverterUnitsThroughTheGearRatio) {
  const CarConfig car = reference_car();
  SensorFrontend fe{car};
  est::ZeroOrderHold zoh;
  drv::Inverter inv{};
  inv.instance = 2;  // RL
  inv.motor_speed_rpm = 12000.0F;
  inv.motor_torque_nm = 10.5F;
  EXPECT_EQ(fe.push(over_the_bus(inv), 1'000'000, zoh), InputKind::kSensor);
  const auto& f = zoh.tick(5'000'000);
  const auto& rl = f.wheel[est::index(est::Wheel::kRL)];
  ASSERT_TRUE(rl.valid());
  EXPECT_NEAR(rl.value.omega_rad_s, 12000.0 * 2.0 * std::numbers::pi / 60.0 / car.gear_ratio, 1e-9);
  EXPECT_NEAR(rl.value.torque_nm, 10.5 * car.gear_ratio, 1e-4);
  EXPECT_EQ(rl.age_ns, 4'000'000);
  EXPECT_FALSE(f.wheel[est::index(est::Wheel::kFL)].valid());
}

TEST(SensorFrontend, ImusSteeringAndReferencesLandInTheirChannels) {
  SensorFrontend fe{reference_car()};
  est::ZeroOrderHold zoh;
  EXPECT_EQ(fe.push(over_the_bus(drv::Imu1{1.5F, -2.25F, 0.5F}), 1, zoh), InputKind::kSensor);
  EXPECT_EQ(fe.push(over_the_bus(drv::Imu2{-3.0F, 4.0F, -0.25F}), 2, zoh), InputKind::kSensor);
  drv::Steering st{};
  st.road_wheel_angle_rad = -0.2F;
  EXPECT_EQ(fe.push(over_the_bus(st), 3, zoh), InputKind::kSensor);
  drv::OpticalVelocity ov{};
  ov.vx_mps = 12.5F;
  ov.vy_mps = -0.75F;
  EXPECT_EQ(fe.push(over_the_bus(ov), 4, zoh), InputKind::kReference);
  const auto& f = zoh.tick(10);
  EXPECT_NEAR(f.imu[0].value.ay_m_s2, -2.25, 1e-3);
  EXPECT_NEAR(f.imu[1].value.ax_m_s2, -3.0, 1e-3);
  EXPECT_NEAR(f.steering.value.delta_rad, -0.2, 1e-4);
  EXPECT_NEAR(f.velocity[est::index(est::VelocitySource::kOptical)].value.vy_m_s, -0.75, 2e-3);

  nn::SignalFrame s{};
  velest::platform::AllocationCounter allocs;
  velest::app::fill_signals(f, s);
  EXPECT_EQ(allocs.count(), 0u);
  EXPECT_NEAR(s[nn::index(nn::Signal::imu1_ax)], 1.5F, 1e-3F);
  EXPECT_NEAR(s[nn::index(nn::Signal::imu2_yaw_rate)], -0.25F, 1e-3F);
  EXPECT_NEAR(s[nn::index(nn::Signal::steering_angle)], -0.2F, 1e-4F);
  EXPECT_TRUE(std::isnan(s[nn::index(nn::Signal::wheel_speed_fl)])) << "never received: NaN, not 0";
  EXPECT_TRUE(std::isnan(s[nn::index(nn::Signal::torque_rr)]));
  // the velocity sensors are network signals too (at the sensor's mount, as received)
  EXPECT_NEAR(s[nn::index(nn::Signal::optical_vx)], 12.5F, 2e-3F);
  EXPECT_NEAR(s[nn::index(nn::Signal::optical_vy)], -0.75F, 2e-3F);
  EXPECT_TRUE(std::isnan(s[nn::index(nn::Signal::gnss_vx)])) << "no GNSS frame yet";
  drv::GnssVelocity g{};
  g.vx_mps = 98.5F;  // velest-can-2.0: above 1.0's 60 m/s
  g.vy_mps = 1.25F;
  EXPECT_EQ(fe.push(over_the_bus(g), 11, zoh), InputKind::kReference);
  velest::app::fill_signals(zoh.tick(15), s);
  EXPECT_NEAR(s[nn::index(nn::Signal::gnss_vx)], 98.5F, 2e-3F);
  EXPECT_NEAR(s[nn::index(nn::Signal::gnss_vy)], 1.25F, 2e-3F);
}

// nn's per-wheel and per-IMU signal tables (the one place the frontend and the
// estimator's substitutions take them from) follow est::Wheel and est::ImuId,
// and every wheel's and IMU's values land in the table's signal.
TEST(SensorFrontend, PerSensorSignalTablesFollowTheWheelAndImuOrder) {
  const std::array<std::string, est::kNumWheels> wheel{"fl", "fr", "rl", "rr"};
  static_assert(est::index(est::Wheel::kFL) == 0 && est::index(est::Wheel::kRR) == 3);
  for (std::size_t w = 0; w < est::kNumWheels; ++w) {
    EXPECT_EQ(nn::name(nn::kWheelSpeedSignals[w]), "wheel_speed_" + wheel[w]);
    EXPECT_EQ(nn::name(nn::kWheelTorqueSignals[w]), "torque_" + wheel[w]);
  }
  const std::array<std::string, 3> imu{"ax", "ay", "yaw_rate"};
  for (std::size_t i = 0; i < est::kNumImus; ++i) {
    EXPECT_EQ(nn::name(nn::kImuSignals[i][nn::kImuAx]), "imu" + std::to_string(i + 1) + "_" + imu[0]);
    EXPECT_EQ(nn::name(nn::kImuSignals[i][nn::kImuAy]), "imu" + std::to_string(i + 1) + "_" + imu[1]);
    EXPECT_EQ(nn::name(nn::kImuSignals[i][nn::kImuYawRate]), "imu" + std::to_string(i + 1) + "_" + imu[2]);
  }
  est::ZohFrame f{};
  for (std::size_t w = 0; w < est::kNumWheels; ++w) {
    f.wheel[w].value.omega_rad_s = 10.0 + static_cast<double>(w);
    f.wheel[w].value.torque_nm = 20.0 + static_cast<double>(w);
    f.wheel[w].age_ns = 0;
  }
  for (std::size_t i = 0; i < est::kNumImus; ++i) {
    f.imu[i].value.ax_m_s2 = 1.0 + static_cast<double>(i);
    f.imu[i].value.ay_m_s2 = 3.0 + static_cast<double>(i);
    f.imu[i].value.yaw_rate_rad_s = 0.5 + static_cast<double>(i);
    f.imu[i].age_ns = 0;
  }
  nn::SignalFrame s{};
  velest::app::fill_signals(f, s);
  for (std::size_t w = 0; w < est::kNumWheels; ++w) {
    EXPECT_FLOAT_EQ(s[nn::index(nn::kWheelSpeedSignals[w])], 10.0F + static_cast<float>(w)) << wheel[w];
    EXPECT_FLOAT_EQ(s[nn::index(nn::kWheelTorqueSignals[w])], 20.0F + static_cast<float>(w)) << wheel[w];
  }
  EXPECT_FLOAT_EQ(s[nn::index(nn::Signal::imu2_ax)], 2.0F);
  EXPECT_FLOAT_EQ(s[nn::index(nn::Signal::imu1_ay)], 3.0F);
  EXPECT_FLOAT_EQ(s[nn::index(nn::Signal::imu2_yaw_rate)], 1.5F);
}

TEST(SensorFrontend, OwnOutputsAreNotInputs) {
  SensorFrontend fe{reference_car()};
  est::ZeroOrderHold zoh;
  EXPECT_EQ(fe.push(drv::Message{}, 1, zoh), InputKind::kNotAnInput);
  EXPECT_EQ(zoh.stats().accepted, 0u);
}
