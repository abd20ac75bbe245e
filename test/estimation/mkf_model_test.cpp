// The MKF's models against finite differences and independent computations.
#include "velest/estimation/mkf_model.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <random>

#include "velest/estimation/vehicle.hpp"

namespace ve = velest::estimation;

namespace {

ve::State random_state(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  ve::State x;
  x << 20.0 * u(rng), 3.0 * u(rng), 2.0 * u(rng), 10.0 * u(rng), 15.0 * u(rng), 1.0 + 0.3 * u(rng);
  return x;
}

}  // namespace

TEST(MkfModel, PropagationJacobianMatchesFiniteDifferences) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 50; ++trial) {
    const ve::State x = random_state(rng);
    const double dt = 0.005;
    const ve::Covariance F = ve::propagation_jacobian(x, dt);
    for (int j = 0; j < ve::kStateDim; ++j) {
      const double h = 1e-6 * (1.0 + std::fabs(x(j)));
      ve::State xp = x, xm = x;
      xp(j) += h;
      xm(j) -= h;
      const ve::State col = (ve::propagate(xp, dt) - ve::propagate(xm, dt)) / (2.0 * h);
      for (int i = 0; i < ve::kStateDim; ++i) {
        EXPECT_NEAR(F(i, j), col(i), 1e-8) << "F(" << i << "," << j << ")";
      }
    }
  }
}

TEST(MkfModel, PropagationIsTheBodyFrameKinematics) {
  // Constant speed on a circle: v' = a + [vy r, -vx r] = 0 when a is the centripetal acceleration.
  ve::State x;
  x << 10.0, 0.0, 0.5, 0.0, 5.0, 1.0;
  const ve::State y = ve::propagate(x, 0.005);
  EXPECT_NEAR(y(ve::kVx), 10.0, 1e-12);
  EXPECT_NEAR(y(ve::kVy), 0.0, 1e-12);
}

TEST(MkfModel, SlipMapInvertsTheMagicFormula) {
  const ve::SlipMapConfig c;
  const double fz = 600.0, radius = 0.231;
  for (double sr = -0.08; sr <= 0.08; sr += 0.005) {
    const double force = c.mf_d * fz * std::sin(c.mf_c * std::atan(c.mf_b * sr));
    if (std::fabs(force) > c.max_force_ratio * c.mf_d * fz) {
      EXPECT_TRUE(std::isnan(ve::slip_ratio_from_torque(c, force * radius, radius, fz))) << sr;
      continue;
    }
    EXPECT_NEAR(ve::slip_ratio_from_torque(c, force * radius, radius, fz), sr, 1e-12) << sr;
  }
  // Low-slip slope: SR ~ F / (B C D Fz).
  const double t_small = 1.0;
  const double linear = t_small / radius / (c.mf_b * c.mf_c * c.mf_d * fz);
  EXPECT_NEAR(ve::slip_ratio_from_torque(c, t_small, radius, fz), linear, 1e-4 * linear);
  // Beyond the configured fraction of the peak force the slip is unknown.
  const double t_limit = 0.95 * c.mf_d * fz * radius;
  EXPECT_TRUE(std::isnan(ve::slip_ratio_from_torque(c, t_limit, radius, fz)));
  EXPECT_TRUE(std::isnan(ve::slip_ratio_from_torque(c, -t_limit, radius, fz)));
}

TEST(MkfModel, WheelLoadsBalance) {
  const ve::SlipMapConfig c;
  const ve::VehicleGeometry g;
  const double vx = 20.0, ax = 4.0, ay = -8.0;
  const auto fz = ve::wheel_loads(c, g.lf_m(), g.lr_m(), g.track_m(), vx, ax, ay);
  const double sum = fz[0] + fz[1] + fz[2] + fz[3];
  EXPECT_NEAR(sum, c.mass_kg * ve::kGravity + c.downforce_n_s2_m2 * vx * vx, 1e-9);
  // Pitch: m ax h / L moves from the front axle to the rear one (static loads are equal here, lf = lr).
  EXPECT_NEAR((fz[2] + fz[3]) - (fz[0] + fz[1]), 2.0 * c.mass_kg * ax * c.cog_height_m / g.wheelbase_m(), 1e-9);
  // Roll: m ay h / track moves between the sides.
  EXPECT_NEAR((fz[1] + fz[3]) - (fz[0] + fz[2]), 2.0 * c.mass_kg * ay * c.cog_height_m / g.track_m(), 1e-9);
  // Roll: ay < 0 (turning right) loads the left wheels.
  EXPECT_GT(fz[0], fz[1]);
  EXPECT_GT(fz[2], fz[3]);
}

TEST(MkfModel, WheelMeasurementMovedToCogRecoversCogVelocity) {
  // Independent computation: the velocity of each wheel centre from the 3-D rigid-body formula
  // v_p = v + omega x p, a wheel rolling exactly along it (no slip angle) with slip ratio sr.
  const ve::VehicleGeometry g;
  const ve::SlipMapConfig c;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 100; ++trial) {
    const Eigen::Vector3d v(5.0 + 15.0 * (u(rng) + 1.0), 2.0 * u(rng), 0.0);
    const Eigen::Vector3d w(0.0, 0.0, 1.5 * u(rng));
    for (std::size_t i = 0; i < ve::kNumWheels; ++i) {
      const Eigen::Vector3d p(g.wheel_m[i].x, g.wheel_m[i].y, 0.0);
      const Eigen::Vector3d vp = v + w.cross(p);
      const double delta = std::atan2(vp.y(), vp.x());
      const double sr = 0.05 * u(rng);
      const double omega = vp.norm() * (1.0 + sr) / g.wheel_radius_m[i];
      const ve::Vec<2> wheel = ve::wheel_velocity(delta, omega, g.wheel_radius_m[i], sr);
      EXPECT_NEAR(wheel(0), vp.x(), 1e-9);
      EXPECT_NEAR(wheel(1), vp.y(), 1e-9);
      const ve::Vec<2> cog = ve::move_to_cog(wheel, w.z(), g.wheel_m[i]);
      EXPECT_NEAR(cog(0), v.x(), 1e-9);
      EXPECT_NEAR(cog(1), v.y(), 1e-9);
    }
  }
  (void)c;
}

TEST(MkfModel, LeverArmAccelerationMatchesDifferentiatedRigidBodyMotion) {
  // World trajectory of the CoG and heading; the accelerometer at p sees the second
  // derivative of its world position, rotated into the body frame.
  auto pos = [](double t) { return Eigen::Vector2d(3.0 * t * t + 10.0 * t, 2.0 * std::sin(t)); };
  auto psi = [](double t) { return 0.4 * t + 0.3 * std::sin(2.0 * t); };
  auto rot = [](double a) {
    Eigen::Matrix2d m;
    m << std::cos(a), -std::sin(a), std::sin(a), std::cos(a);
    return m;
  };
  const ve::Vec2 p{-0.35, -0.10};
  const Eigen::Vector2d pb(p.x, p.y);
  const double h = 1e-3;
  for (double t = 0.1; t < 3.0; t += 0.37) {
    auto point = [&](double tt) -> Eigen::Vector2d { return pos(tt) + rot(psi(tt)) * pb; };
    const Eigen::Vector2d acc_point_w = (point(t + h) - 2.0 * point(t) + point(t - h)) / (h * h);
    const Eigen::Vector2d acc_cog_w = (pos(t + h) - 2.0 * pos(t) + pos(t - h)) / (h * h);
    const double r = (psi(t + h) - psi(t - h)) / (2.0 * h);
    const double rdot = (psi(t + h) - 2.0 * psi(t) + psi(t - h)) / (h * h);
    const Eigen::Vector2d a_b = rot(psi(t)).transpose() * acc_cog_w;
    const Eigen::Vector2d ap_b = rot(psi(t)).transpose() * acc_point_w;
    const ve::Vec<2> model = ve::accel_at_point(a_b.x(), a_b.y(), r, rdot, p);
    EXPECT_NEAR(model(0), ap_b.x(), 1e-4);
    EXPECT_NEAR(model(1), ap_b.y(), 1e-4);
  }
}

TEST(MkfModel, GeometryValidation) {
  ve::VehicleGeometry g;
  EXPECT_EQ(ve::validate(g), ve::GeometryError::kNone);
  g.wheel_radius_m[2] = 0.0;
  EXPECT_EQ(ve::validate(g), ve::GeometryError::kBadRadius);
  g = ve::VehicleGeometry{};
  std::swap(g.wheel_m[0], g.wheel_m[2]);
  EXPECT_EQ(ve::validate(g), ve::GeometryError::kWheelsNotAtCorners);
  g = ve::VehicleGeometry{};
  g.imu_m[1].x = std::nan("");
  EXPECT_EQ(ve::validate(g), ve::GeometryError::kNonFinite);
}
