// A simulated drive written out as a team's CSV and imported again gives the
// same feature files (velest-features, the binary) as the original log.
//  1. One row per CAN frame, every signal in velest's units, empty cells for
//     the other sensors: the imported log decodes to the same values at the
//     same microseconds, so the feature files are bit-identical at 200 Hz and
//     at 100 Hz (every column, truth included).
//  2. The worked example's logger layout (100 Hz rows, ';', ms, g, deg/s,
//     km/h, deg, one IMU, no torques): the 8 mapped signals are bit-identical
//     to the original's features on the same 100 Hz instants (the unit
//     conversions round-trip far inside half a DBC step, so the re-encoded raw
//     values are the original ones); the reference columns within 1e-6
//     relative (float32 of a km/h value printed with 12 digits).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include "import_test_util.hpp"
#include "velest/nn/feature_file.hpp"

namespace {

namespace vi = velest::import;
namespace nn = velest::nn;
using vi::testing::bin;
using vi::testing::Scratch;
using vi::testing::src;

constexpr const char* kSiMapping = R"(
[csv]
time_column = "t_us"
time_unit = "us"
empty_cells = "no_sample"
[signals]
imu1_ax = { column = "imu1_ax", unit = "m/s^2" }
imu1_ay = { column = "imu1_ay", unit = "m/s^2" }
imu1_yaw_rate = { column = "imu1_r", unit = "rad/s" }
imu2_ax = { column = "imu2_ax", unit = "m/s^2" }
imu2_ay = { column = "imu2_ay", unit = "m/s^2" }
imu2_yaw_rate = { column = "imu2_r", unit = "rad/s" }
wheel_speed_fl = { column = "ws_fl", unit = "rad/s" }
wheel_speed_fr = { column = "ws_fr", unit = "rad/s" }
wheel_speed_rl = { column = "n_rl", unit = "rpm", at = "motor" }
wheel_speed_rr = { column = "ws_rr", unit = "rad/s" }
torque_fl = { column = "tq_fl", unit = "N m" }
torque_fr = { column = "tq_fr", unit = "N m" }
torque_rl = { column = "tq_rl", unit = "N m", at = "motor" }
torque_rr = { column = "tq_rr", unit = "N m" }
steering_angle = { column = "steer", unit = "rad" }
[reference_sensors]
optical_vx = { column = "opt_vx", unit = "m/s" }
optical_vy = { column = "opt_vy", unit = "m/s" }
gnss_vx = { column = "gnss_vx", unit = "m/s" }
gnss_vy = { column = "gnss_vy", unit = "m/s" }
)";

void features(const std::string& log, const std::string& truth, const std::string& out, int rate_hz) {
  const std::string cmd = bin("tools/features/velest-features") + " --log " + log + " --truth " + truth + " --out " +
                          out + " --rate-hz " + std::to_string(rate_hz) + " 2>/dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
}

nn::FeatureTable read(const std::string& path) {
  nn::FeatureTable t;
  const auto err = nn::read_feature_file(path, t);
  EXPECT_FALSE(err) << err->message;
  return t;
}

bool same(float a, float b) { return a == b || (std::isnan(a) && std::isnan(b)); }

TEST(ImportRoundTrip, OneRowPerFrameGivesBitIdenticalFeatures) {
  Scratch dir{"roundtrip"};
  const auto car = vi::testing::reference_car();
  const std::string sample = src("test/data/sim/sample");
  const auto m = vi::parse_mapping(kSiMapping, "si.toml");
  vi::export_csv(m, car, {sample + ".log", "", dir.path("team.csv"), 0.0});
  const vi::ImportedDrive d = vi::import_csv(m, car, {dir.path("team.csv")}, 200.0);
  EXPECT_EQ(d.signals.size(), nn::kSignalCount);
  vi::write_drive(d, dir.path("imported"), "test", "si.toml", car);
  for (const int rate : {200, 100}) {
    SCOPED_TRACE(rate);
    features(sample + ".log", sample + ".truth.csv", dir.path("orig.vfeat"), rate);
    features(dir.path("imported.log"), sample + ".truth.csv", dir.path("imp.vfeat"), rate);
    const auto a = read(dir.path("orig.vfeat"));
    const auto b = read(dir.path("imp.vfeat"));
    ASSERT_EQ(a.columns.size(), b.columns.size());
    ASSERT_EQ(a.rows(), b.rows());
    EXPECT_EQ(a.t0_s, b.t0_s);
    std::size_t diff = 0;
    for (std::size_t i = 0; i < a.data.size(); ++i) {
      diff += same(a.data[i], b.data[i]) ? 0U : 1U;
    }
    EXPECT_EQ(diff, 0U) << "of " << a.data.size() << " cells";
  }
}

TEST(ImportRoundTrip, TeamLoggerLayoutAtHundredHertz) {
  Scratch dir{"team"};
  const auto car = vi::testing::reference_car();
  const std::string sample = src("test/data/sim/sample");
  const std::string mapping = src("tools/import/example/team-logger.toml");
  const auto m = vi::read_mapping(mapping);
  vi::export_csv(m, car, {sample + ".log", sample + ".truth.csv", dir.path("team.csv"), 100.0});
  const vi::ImportedDrive d = vi::import_csv(m, car, {dir.path("team.csv")}, 100.0);
  EXPECT_EQ(d.signals.size(), 8U);
  vi::write_drive(d, dir.path("imported"), "train", mapping, car);
  features(sample + ".log", sample + ".truth.csv", dir.path("orig.vfeat"), 100);
  features(dir.path("imported.log"), dir.path("imported.truth.csv"), dir.path("imp.vfeat"), 100);
  const auto a = read(dir.path("orig.vfeat"));
  const auto b = read(dir.path("imp.vfeat"));
  // The logger's first row is where every sensor had reported: the same 100 Hz grid, a few rows later.
  const double shift = (b.t0_s - a.t0_s) * 100.0;
  ASSERT_NEAR(shift, std::round(shift), 1e-6);
  const auto off = static_cast<std::size_t>(std::lround(shift));
  ASSERT_GT(b.rows(), 2000U);
  ASSERT_LE(b.rows() + off, a.rows() + 1);
  std::size_t compared = 0;
  for (const auto& col : {"imu1_ax", "imu1_ay", "imu1_yaw_rate", "wheel_speed_fl", "wheel_speed_fr", "wheel_speed_rl",
                          "wheel_speed_rr", "steering_angle"}) {
    const auto ca = a.column(col);
    const auto cb = b.column(col);
    ASSERT_TRUE(ca && cb) << col;
    for (std::size_t r = 0; r + off < a.rows() && r < b.rows(); ++r) {
      ASSERT_TRUE(same(a.at(r + off, *ca), b.at(r, *cb))) << col << " row " << r;
      ++compared;
    }
  }
  for (const auto& col : {"truth.vx", "truth.vy"}) {
    const auto ca = a.column(col);
    const auto cb = b.column(col);
    ASSERT_TRUE(ca && cb) << col;
    for (std::size_t r = 0; r + off < a.rows() && r < b.rows(); ++r) {
      const float x = a.at(r + off, *ca);
      ASSERT_NEAR(b.at(r, *cb), x, 1e-6F * std::max(1.0F, std::fabs(x))) << col << " row " << r;
    }
  }
  EXPECT_GT(compared, 8U * 2000U);
}

}  // namespace
