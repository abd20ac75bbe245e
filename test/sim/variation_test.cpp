// Randomised cars and sensors (variation.hpp): deterministic in the seed, inside the ranges,
// written to the meta file exactly, and used by the simulation.
#include "velest/sim/variation.hpp"

#include <gtest/gtest.h>

#include <toml++/toml.h>
#include <cmath>
#include <filesystem>

#include "test_paths.hpp"
#include "velest/sim/drive.hpp"

namespace velest::sim {
namespace {

namespace fs = std::filesystem;

TEST(Variation, SameSeedSameCarOtherSeedOtherCar) {
  const CarVariation a = sample_variation(42);
  const CarVariation b = sample_variation(42);
  const CarVariation c = sample_variation(43);
  const auto fa = variation_fields(a);
  const auto fb = variation_fields(b);
  const auto fc = variation_fields(c);
  std::size_t differ = 0;
  for (std::size_t i = 0; i < kVariationFields; ++i) {
    EXPECT_EQ(fa[i].value, fb[i].value) << fa[i].name;
    differ += fa[i].value != fc[i].value ? 1U : 0U;
  }
  EXPECT_EQ(differ, kVariationFields);
  EXPECT_EQ(a.seed, 42U);
}

TEST(Variation, ValuesInsideTheRangesAndSpanningThem) {
  const VariationRanges& r = kVariationRanges;
  double mass_lo = 9.0;
  double mass_hi = 0.0;
  double agg_hi = 0.0;
  double yaw_hi = 0.0;
  for (std::uint64_t s = 1; s <= 2000; ++s) {
    const CarVariation v = sample_variation(s);
    ASSERT_TRUE(variation_in_ranges(v)) << "seed " << s;
    mass_lo = std::min(mass_lo, v.mass_scale);
    mass_hi = std::max(mass_hi, v.mass_scale);
    agg_hi = std::max(agg_hi, v.aggression);
    yaw_hi = std::max(yaw_hi, std::abs(v.imu_yaw_rad[0]));
  }
  // the ranges are used, not only their middle
  EXPECT_LT(mass_lo, r.mass_scale.lo + 0.01);
  EXPECT_GT(mass_hi, r.mass_scale.hi - 0.01);
  EXPECT_GT(agg_hi, 1.29);
  EXPECT_GT(yaw_hi, 0.99 * 3.141592653589793 / 180.0);
  // the ranges
  EXPECT_DOUBLE_EQ(r.mass_scale.lo, 0.9);
  EXPECT_DOUBLE_EQ(r.tyre_friction_scale.hi, 1.15);
  EXPECT_DOUBLE_EQ(r.ambient_C.lo, 20.0);
  EXPECT_DOUBLE_EQ(r.ambient_C.hi, 60.0);
  EXPECT_DOUBLE_EQ(r.wheel_radius_scale.hi, 1.02);
  EXPECT_NEAR(r.imu_yaw_rad.hi, 3.141592653589793 / 180.0, 1e-6);
  EXPECT_DOUBLE_EQ(r.aggression.hi, 1.3);
  CarVariation bad = sample_variation(1);
  bad.mass_scale = 1.2;
  EXPECT_FALSE(variation_in_ranges(bad));
}

TEST(Variation, AppliedToTheCarAndTheSensors) {
  CarVariation v;
  v.mass_scale = 1.1;
  v.cog_x_scale = 1.1;
  v.tyre_friction_scale = 0.9;
  v.wheel_radius_scale = {1.02, 1.0, 0.98, 1.0};
  v.imu_offset_m[0] = {0.01, -0.02};
  v.imu_yaw_rad = {0.01, -0.01};
  v.noise_scale = 2.0;
  v.steering_offset_rad = 0.005;
  const CarParams c = apply_variation(kDefaultCar, v);
  EXPECT_DOUBLE_EQ(c.mass_kg, 1.1 * kDefaultCar.mass_kg);
  EXPECT_NEAR(c.lf_m(), 1.1 * kDefaultCar.lf_m(), 1e-12);
  EXPECT_NEAR(c.wheelbase_m(), kDefaultCar.wheelbase_m(), 1e-12);  // the CoG moves, the wheels do not
  EXPECT_NEAR(c.imu1_pos.x_m - c.wheel_pos[kFL].x_m, kDefaultCar.imu1_pos.x_m - kDefaultCar.lf_m() + 0.01, 1e-12);
  EXPECT_DOUBLE_EQ(c.imu1_pos.y_m, kDefaultCar.imu1_pos.y_m - 0.02);
  EXPECT_DOUBLE_EQ(c.tyre.lateral.D, 0.9 * kDefaultCar.tyre.lateral.D);
  EXPECT_DOUBLE_EQ(c.wheel_radius_m[kFL], 1.02 * kDefaultCar.wheel_radius_m[kFL]);
  EXPECT_DOUBLE_EQ(c.wheel_radius_m[kRL], 0.98 * kDefaultCar.wheel_radius_m[kRL]);
  const SensorSpecs s = apply_variation(kDefaultSensors, v);
  EXPECT_DOUBLE_EQ(s.imu1.accel_noise_m_s2, 2.0 * kDefaultSensors.imu1.accel_noise_m_s2);
  EXPECT_DOUBLE_EQ(s.imu2.mount_yaw_rad, -0.01);
  EXPECT_DOUBLE_EQ(s.steering_offset_mean_rad, 0.005);
}

DriveSpec short_drive() {
  DriveSpec d;
  d.name = "variation_test";
  d.track = TrackKind::kAutocross;
  d.track_seed = 5;
  d.track_length_m = 300.0;
  d.duration_s = 15.0;
  d.seed = 11;
  return d;
}

TEST(Variation, TheSimulationUsesIt) {
  const DriveResult ref = run_drive(short_drive());
  // the identity variation is the reference car, bit for bit
  CarVariation same;
  same.ambient_C = 25.0;
  same.tyre_temp_C = 25.0;
  const DriveResult same_r = run_drive(with_variation(short_drive(), same));
  ASSERT_EQ(same_r.truth.size(), ref.truth.size());
  EXPECT_EQ(same_r.truth.back().vx, ref.truth.back().vx);
  EXPECT_EQ(same_r.events.size(), ref.events.size());
  // a 10 % heavier car accelerates less: slower at the same instant of the launch
  CarVariation heavy = same;
  heavy.mass_scale = 1.1;
  DriveSpec accel = short_drive();
  accel.track = TrackKind::kAcceleration;
  DriveSpec accel_heavy = with_variation(accel, heavy);
  const DriveResult a = run_drive(accel);
  const DriveResult h = run_drive(accel_heavy);
  // 1.0 s after the start of the launch (2 s standstill)
  const auto at = [](const DriveResult& r, double t) { return r.truth.at(static_cast<std::size_t>(t * 200.0)).vx; };
  EXPECT_LT(at(h, 3.0), at(a, 3.0) - 0.2) << "reference " << at(a, 3.0) << " m/s, heavy " << at(h, 3.0);
  // lower tyre grip: lower peak lateral acceleration on the same track
  CarVariation slippery = same;
  slippery.tyre_friction_scale = 0.85;
  const DriveResult s = run_drive(with_variation(short_drive(), slippery));
  EXPECT_LT(s.peak_ay_m_s2, 0.95 * ref.peak_ay_m_s2);
  // hot tyres at the start: the truth's tyre temperature starts there
  CarVariation hot = same;
  hot.tyre_temp_C = 58.0;
  const DriveResult t = run_drive(with_variation(short_drive(), hot));
  EXPECT_NEAR(t.truth.front().tyre_temp_C, 58.0, 0.01);
  EXPECT_NEAR(ref.truth.front().tyre_temp_C, 25.0, 0.01);
  // a spec whose ambient differs from its variation's is refused
  DriveSpec bad = with_variation(short_drive(), same);
  bad.ambient_C = 40.0;
  EXPECT_THROW((void)run_drive(bad), std::invalid_argument);
}

TEST(Variation, TheTruthIsAtTheReferenceCarsCog) {
  // a CoG 10 % of lf further back: the truth stays at the point the ECU's car file calls the CoG, so
  // the rear axle's lateral velocity is vy - lr r with the reference car's lr (not the varied car's)
  CarVariation back;
  back.ambient_C = 25.0;
  back.tyre_temp_C = 25.0;
  back.cog_x_scale = 1.1;
  const DriveResult r = run_drive(with_variation(short_drive(), back));
  const double lr_ref = kDefaultCar.lr_m();
  const double lr_true = apply_variation(kDefaultCar, back).lr_m();
  ASSERT_NEAR(lr_ref - lr_true, 0.1 * kDefaultCar.lf_m(), 1e-12);
  double worst = 0.0;
  double moved = 0.0;  // how far the true CoG's vy is from the reference point's: r dx
  std::size_t n = 0;
  for (const TruthRow& w : r.truth) {
    if (w.vx > 3.0) {
      worst = std::max(worst, std::abs(std::tan(w.beta_rear) * w.vx - (w.vy - lr_ref * w.r)));
      moved = std::max(moved, std::abs(w.r * (lr_ref - lr_true)));
      ++n;
    }
  }
  ASSERT_GT(n, 100U);
  EXPECT_LT(worst, 1e-9);
  EXPECT_GT(moved, 0.03);  // the check above tells the two points apart
}

TEST(Variation, MetaRoundTripsExactly) {
  const fs::path dir = fs::path{velest::test::temp_path("variation_test")};
  fs::create_directories(dir);
  DriveSpec d = with_variation(short_drive(), sample_variation(77));
  d.duration_s = 3.0;
  const DriveResult r = run_drive(d);
  const std::string path = (dir / "v.meta.toml").string();
  write_meta(r, path, 0);
  const toml::table t = toml::parse_file(path);
  EXPECT_EQ(t["variation"]["seed"].value<std::int64_t>().value_or(-1), 77);
  for (const VariationField& f : variation_fields(*d.variation)) {
    const auto v = t["variation"][f.name].value<double>();
    ASSERT_TRUE(v.has_value()) << f.name;
    EXPECT_EQ(*v, f.value) << f.name;
  }
  EXPECT_DOUBLE_EQ(t["ambient_C"].value<double>().value_or(-1.0), std::round(d.ambient_C * 10.0) / 10.0);
  // a drive without a variation has no [variation] table
  const DriveResult plain = run_drive([] {
    DriveSpec p = short_drive();
    p.duration_s = 3.0;
    return p;
  }());
  write_meta(plain, path, 0);
  EXPECT_FALSE(toml::parse_file(path).contains("variation"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace velest::sim
