#include "velest/sim/tyre.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "velest/sim/car.hpp"

namespace velest::sim {
namespace {

const TyreParams& tp() { return kDefaultCar.tyre; }

TEST(Tyre, ZeroSlipZeroForce) {
  const TyreForces f = tyre_forces(tp(), 500.0, 0.0, 0.0, 1.0, 1.0);
  EXPECT_DOUBLE_EQ(f.fx_N, 0.0);
  EXPECT_DOUBLE_EQ(f.fy_N, 0.0);
  EXPECT_GT(f.dfx_dkappa, 0.0);
}

TEST(Tyre, OddSymmetry) {
  const TyreForces a = tyre_forces(tp(), 500.0, 0.1, 0.05, 1.0, 1.0);
  const TyreForces b = tyre_forces(tp(), 500.0, -0.1, -0.05, 1.0, 1.0);
  EXPECT_NEAR(a.fx_N, -b.fx_N, 1e-9);
  EXPECT_NEAR(a.fy_N, -b.fy_N, 1e-9);
}

TEST(Tyre, LateralPeakNearEightDegreesAndFriction) {
  double best = 0.0;
  double best_alpha = 0.0;
  for (double a = 0.0; a < 0.4; a += 0.001) {
    const double fy = tyre_forces(tp(), tp().nominal_load_N, 0.0, a, 1.0, 1.0).fy_N;
    if (fy > best) {
      best = fy;
      best_alpha = a;
    }
  }
  EXPECT_NEAR(best / tp().nominal_load_N, tp().lateral.D, 1e-3);
  EXPECT_GT(best_alpha, 0.12);
  EXPECT_LT(best_alpha, 0.16);
}

TEST(Tyre, LongitudinalPeakNearFifteenPercent) {
  double best = 0.0;
  double best_k = 0.0;
  for (double k = 0.0; k < 0.5; k += 0.001) {
    const double fx = tyre_forces(tp(), tp().nominal_load_N, k, 0.0, 1.0, 1.0).fx_N;
    if (fx > best) {
      best = fx;
      best_k = k;
    }
  }
  EXPECT_GT(best_k, 0.12);
  EXPECT_LT(best_k, 0.20);
}

TEST(Tyre, CombinedSlipReducesBoth) {
  const TyreForces pure_y = tyre_forces(tp(), 500.0, 0.0, 0.1, 1.0, 1.0);
  const TyreForces pure_x = tyre_forces(tp(), 500.0, 0.15, 0.0, 1.0, 1.0);
  const TyreForces both = tyre_forces(tp(), 500.0, 0.15, 0.1, 1.0, 1.0);
  EXPECT_LT(both.fy_N, 0.8 * pure_y.fy_N);
  EXPECT_LT(both.fx_N, 0.8 * pure_x.fx_N);
}

TEST(Tyre, LoadSensitivityAndGripScale) {
  const double mu_low = tyre_forces(tp(), 300.0, 0.0, 0.14, 1.0, 1.0).fy_N / 300.0;
  const double mu_high = tyre_forces(tp(), 900.0, 0.0, 0.14, 1.0, 1.0).fy_N / 900.0;
  EXPECT_GT(mu_low, mu_high);
  const double wet = tyre_forces(tp(), 500.0, 0.0, 0.14, 0.7, 1.0).fy_N;
  const double dry = tyre_forces(tp(), 500.0, 0.0, 0.14, 1.0, 1.0).fy_N;
  EXPECT_NEAR(wet / dry, 0.7, 1e-9);
  EXPECT_DOUBLE_EQ(tyre_forces(tp(), 0.0, 0.1, 0.1, 1.0, 1.0).fx_N, 0.0);
}

TEST(Tyre, DerivativeMatchesFiniteDifference) {
  for (double k : {-0.3, -0.05, 0.0, 0.02, 0.1, 0.25}) {
    const double h = 1e-6;
    const double fd =
        (tyre_forces(tp(), 500.0, k + h, 0.03, 1.0, 1.0).fx_N - tyre_forces(tp(), 500.0, k - h, 0.03, 1.0, 1.0).fx_N) /
        (2 * h);
    const double an = tyre_forces(tp(), 500.0, k, 0.03, 1.0, 1.0).dfx_dkappa;
    EXPECT_NEAR(an, std::max(0.0, fd), 1e-3 * std::max(1.0, std::abs(fd))) << "kappa " << k;
  }
}

}  // namespace
}  // namespace velest::sim
