#include "velest/sim/vehicle.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace velest::sim {
namespace {

Vehicle flat_car() { return Vehicle(kDefaultCar, surface(SurfaceKind::kFlat), 25.0, 1); }

TEST(Vehicle, StaysAtRestWithoutInput) {
  Vehicle v = flat_car();
  for (int i = 0; i < 2000; ++i) {
    v.step({}, 0.001);
  }
  EXPECT_NEAR(v.state().vx_m_s, 0.0, 1e-9);
  EXPECT_NEAR(v.state().vy_m_s, 0.0, 1e-9);
  EXPECT_NEAR(v.state().x_m, 0.0, 1e-9);
  double fz = 0.0;
  for (double f : v.outputs().fz_N) {
    fz += f;
  }
  EXPECT_NEAR(fz, kDefaultCar.mass_kg * kGravity_m_s2, 1e-6);
}

TEST(Vehicle, CoastDownMatchesDragAndRollingResistance) {
  Vehicle v = flat_car();
  v.set_speed(20.0);
  v.step({}, 0.001);
  const double expected = -(kDefaultCar.drag_N_s2_m2 * 400.0 +
                            kDefaultCar.tyre.rolling_resistance *
                                (kDefaultCar.mass_kg * kGravity_m_s2 + kDefaultCar.downforce_N_s2_m2 * 400.0)) /
                          kDefaultCar.mass_kg;
  EXPECT_NEAR(v.outputs().ax_m_s2, expected, 0.05);
}

TEST(Vehicle, DownforceAddsLoad) {
  Vehicle v = flat_car();
  v.set_speed(25.0);
  v.step({}, 0.001);
  double fz = 0.0;
  for (double f : v.outputs().fz_N) {
    fz += f;
  }
  EXPECT_NEAR(fz, kDefaultCar.mass_kg * kGravity_m_s2 + kDefaultCar.downforce_N_s2_m2 * 625.0, 30.0);
}

TEST(Vehicle, DriveTorqueAcceleratesAndShiftsLoadRearwards) {
  Vehicle v = flat_car();
  VehicleInput in;
  in.motor_torque_cmd_Nm = {8.0, 8.0, 8.0, 8.0};
  for (int i = 0; i < 1000; ++i) {
    v.step(in, 0.001);
  }
  EXPECT_GT(v.state().vx_m_s, 5.0);
  EXPECT_GT(v.outputs().fz_N[kRL], v.outputs().fz_N[kFL] + 50.0);
  EXPECT_NEAR(v.state().vy_m_s, 0.0, 1e-9);
}

TEST(Vehicle, SteadyCornerIsConsistent) {
  // constant steer and speed-holding torque: ay = vx r in the steady state (vy constant)
  Vehicle v = flat_car();
  v.set_speed(10.0);
  VehicleInput in;
  in.steer_cmd_rad = 0.08;
  for (int i = 0; i < 6000; ++i) {
    const double t = 2.0 + 20.0 * (10.0 - v.state().vx_m_s);
    in.motor_torque_cmd_Nm = {t, t, t, t};
    v.step(in, 0.001);
  }
  const auto& s = v.state();
  EXPECT_GT(s.r_rad_s, 0.3);  // turning left
  EXPECT_NEAR(v.outputs().ay_m_s2, s.vx_m_s * s.r_rad_s, 0.05 * std::abs(v.outputs().ay_m_s2));
  // load moves to the outside (right) wheels
  EXPECT_GT(v.outputs().fz_N[kFR], v.outputs().fz_N[kFL]);
  // Ackermann: the inner (left) front wheel steers more
  EXPECT_GT(v.outputs().steer_rad[kFL], v.outputs().steer_rad[kFR]);
}

TEST(Vehicle, AccelerationDefinitionMatchesTheModel) {
  // ax = dvx/dt - vy r, ay = dvy/dt + vx r (the paper's propagation model)
  Vehicle v = flat_car();
  v.set_speed(12.0);
  VehicleInput in;
  in.steer_cmd_rad = 0.1;
  in.motor_torque_cmd_Nm = {5.0, 5.0, 12.0, 12.0};
  for (int i = 0; i < 800; ++i) {
    v.step(in, 0.001);
  }
  const VehicleState a = v.state();
  v.step(in, 0.001);
  const VehicleOutputs o = v.outputs();  // evaluated at state a
  const VehicleState b = v.state();
  EXPECT_NEAR((b.vx_m_s - a.vx_m_s) / 0.001 - a.vy_m_s * a.r_rad_s, o.ax_m_s2, 1e-6);
  EXPECT_NEAR((b.vy_m_s - a.vy_m_s) / 0.001 + a.vx_m_s * a.r_rad_s, o.ay_m_s2, 1e-6);
}

TEST(Vehicle, SteeringIsRateLimited) {
  Vehicle v = flat_car();
  VehicleInput in;
  in.steer_cmd_rad = 0.4;
  for (int i = 0; i < 100; ++i) {
    v.step(in, 0.001);
  }
  EXPECT_LE(v.state().steer_rad, kDefaultCar.steering.max_rate_rad_s * 0.1 + 1e-9);
  EXPECT_GT(v.state().steer_rad, 0.05);
}

TEST(Vehicle, MotorTorqueFollowsFirstOrderAndPowerLimit) {
  Vehicle v = flat_car();
  v.set_speed(25.0);
  VehicleInput in;
  in.motor_torque_cmd_Nm = {21.0, 21.0, 21.0, 21.0};
  v.step(in, 0.001);
  EXPECT_LT(v.state().motor_torque_Nm[0], 21.0 * 0.2);
  for (int i = 0; i < 200; ++i) {
    v.step(in, 0.001);
  }
  // 80 kW total at 25 m/s: per motor P / (omega * gear)
  const double w_motor = v.state().omega_rad_s[0] * kDefaultCar.gear_ratio;
  double p = 0.0;
  for (double t : v.state().motor_torque_Nm) {
    p += t * w_motor;
  }
  EXPECT_LE(p, kDefaultCar.motor.total_power_W * 1.02);
  EXPECT_GT(p, kDefaultCar.motor.total_power_W * 0.9);
}

TEST(Vehicle, BrakesStopTheCarAndHoldIt) {
  Vehicle v = flat_car();
  v.set_speed(15.0);
  VehicleInput in;
  in.brake_cmd_Nm = {300.0, 300.0, 200.0, 200.0};
  for (int i = 0; i < 5000; ++i) {
    v.step(in, 0.001);
  }
  EXPECT_NEAR(v.state().vx_m_s, 0.0, 0.05);
  for (double w : v.state().omega_rad_s) {
    EXPECT_NEAR(w, 0.0, 1e-9);
  }
}

}  // namespace
}  // namespace velest::sim
