// The tyre model's two-lane atan and sin (pair_math.hpp) against glibc's correctly rounded functions,
// and the tyre balance built on them against the same formulas through std::atan and std::sin.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <random>

#include "velest/estimation/pair_math.hpp"
#include "velest/estimation/tyre_model.hpp"

namespace {

using velest::estimation::atan_lane;
using velest::estimation::atan_pair;
using velest::estimation::Pair;
using velest::estimation::sin_lane;
using velest::estimation::sin_pair;

// |a - b| in units in the last place of b.
double ulps(double a, double b) {
  if (a == b) {
    return 0.0;
  }
  const double m = std::fabs(b);
  const double ulp = m == 0.0 ? std::numeric_limits<double>::denorm_min()
                              : std::nextafter(m, std::numeric_limits<double>::infinity()) - m;
  return std::fabs(a - b) / ulp;
}

TEST(PairMath, AtanIsWithinTwoUlpOfGlibcFromTinyToHugeArguments) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> mantissa(-1.0, 1.0);
  std::uniform_int_distribution<int> exponent(-40, 40);
  double worst = 0.0;
  double worst_x = 0.0;
  for (int i = 0; i < 1'000'000; ++i) {
    const double x = std::ldexp(mantissa(rng), exponent(rng));
    const double e = ulps(atan_lane(x), std::atan(x));
    if (e > worst) {
      worst = e;
      worst_x = x;
    }
  }
  EXPECT_LE(worst, 2.0) << "at x = " << worst_x;
}

TEST(PairMath, AtanAtItsRangeBoundsAndSpecialValues) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  for (const double b : {velest::estimation::pair_detail::kTanPi8, velest::estimation::pair_detail::kTan3Pi8, 1.0}) {
    for (const double x : {std::nextafter(b, 0.0), b, std::nextafter(b, inf)}) {
      EXPECT_LE(ulps(atan_lane(x), std::atan(x)), 2.0) << x;
      EXPECT_LE(ulps(atan_lane(-x), std::atan(-x)), 2.0) << -x;
    }
  }
  EXPECT_EQ(atan_lane(0.0), 0.0);
  EXPECT_TRUE(std::signbit(atan_lane(-0.0)));
  EXPECT_EQ(atan_lane(inf), std::atan(inf));
  EXPECT_EQ(atan_lane(-inf), std::atan(-inf));
  EXPECT_TRUE(std::isnan(atan_lane(std::numeric_limits<double>::quiet_NaN())));
}

TEST(PairMath, SinIsWithinTwoUlpOfGlibcOnMinusPiToPi) {
  std::mt19937_64 rng(22);
  std::uniform_real_distribution<double> x_of(-M_PI, M_PI);
  double worst = 0.0;
  double worst_x = 0.0;
  for (int i = 0; i < 1'000'000; ++i) {
    const double x = x_of(rng);
    const double e = ulps(sin_lane(x), std::sin(x));
    if (e > worst) {
      worst = e;
      worst_x = x;
    }
  }
  EXPECT_LE(worst, 2.0) << "at x = " << worst_x;
  for (const double x : {M_PI_2, std::nextafter(M_PI_2, 0.0), std::nextafter(M_PI_2, 4.0), M_PI, 1e-300, 0.1}) {
    EXPECT_LE(ulps(sin_lane(x), std::sin(x)), 2.0) << x;
    EXPECT_LE(ulps(sin_lane(-x), std::sin(-x)), 2.0) << -x;
  }
  EXPECT_TRUE(std::signbit(sin_lane(-0.0)));
  EXPECT_TRUE(std::isnan(sin_lane(std::numeric_limits<double>::quiet_NaN())));
}

TEST(PairMath, EachLaneIsItsOwnArgumentsResult) {
  const Pair a = atan_pair(Pair{0.3, -7.0});
  EXPECT_EQ(a[0], atan_lane(0.3));
  EXPECT_EQ(a[1], atan_lane(-7.0));
  const Pair s = sin_pair(Pair{2.5, -0.01});
  EXPECT_EQ(s[0], sin_lane(2.5));
  EXPECT_EQ(s[1], sin_lane(-0.01));
}

// The balance through the pairs equals the same formulas through glibc to the functions' few ulp, over
// states far outside a car's (sideslip to 60 degrees, reversing wheels, spinning on the spot) and for a
// shape factor C above 2, where the tyre model falls back to std::sin.
TEST(PairMath, TyreBalanceMatchesTheFormulasThroughGlibc) {
  namespace es = velest::estimation;
  es::VehicleGeometry g{};
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (const double c : {1.38, 2.6}) {
    es::MkfTyreConfig t{};
    t.mf_c = c;
    for (int i = 0; i < 2000; ++i) {
      const double vx = 15.0 + 14.0 * u(rng);
      const double vy = 8.0 * u(rng);
      const double r = 3.0 * u(rng);
      const double delta = 0.4 * u(rng);
      const std::array<double, es::kNumWheels> torque{300 * u(rng), 300 * u(rng), 500 * u(rng), 500 * u(rng)};
      const std::array<double, es::kNumWheels> fz{700 + 300 * u(rng), 700 + 300 * u(rng), 800 + 300 * u(rng),
                                                  800 + 300 * u(rng)};
      const es::TyreBalance b = es::tyre_balance(t, g, vx, vy, r, delta, torque, fz);
      // The reference: the same model, wheel by wheel, with std::atan2 and std::sin.
      double fy_sum = 0.0;
      double mz = 0.0;
      for (std::size_t w = 0; w < es::kNumWheels; ++w) {
        const bool front = w < 2;
        const es::Vec2 p = g.wheel_m[w];
        const double limit = es::peak_friction(t, fz[w]) * fz[w];
        double fx = torque[w] / g.wheel_radius_m[w];
        double share = 1.0;
        if (!(std::fabs(fx) < limit)) {
          fx = std::copysign(limit, fx);
          share = 0.0;
        } else {
          share = std::sqrt(1.0 - (fx / limit) * (fx / limit));
        }
        const double steer = front ? delta : 0.0;
        const double alpha = steer - std::atan2(vy + r * p.x, vx - r * p.y);
        const double bx = t.mf_b * alpha;
        const double fy = limit * share * std::sin(t.mf_c * std::atan(bx - t.mf_e * (bx - std::atan(bx))));
        const double cs = std::cos(steer);
        const double sn = std::sin(steer);
        const double fbx = fx * cs - fy * sn;
        const double fby = fx * sn + fy * cs;
        fy_sum += fby;
        mz += p.x * fby - p.y * fbx;
      }
      // Forces of kN: 1e-9 N is 1e-12 of them, far below the filter's force noise (tens of N).
      ASSERT_NEAR(b.fy_n, fy_sum, 1e-9) << "C " << c << " case " << i;
      ASSERT_NEAR(b.mz_nm, mz, 1e-9) << "C " << c << " case " << i;
    }
  }
}

}  // namespace
