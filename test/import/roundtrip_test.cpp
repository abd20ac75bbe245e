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
//  3. The sample drive in a team's own DBC (test/data/can/team.dbc + team.map,
//     Motorola IMU in g, extended-ID inverters, steering in deg), imported
//     with `velest-import candump`: its features equal what velest-features
//     builds from the team's log through the team's DBC within half a step
//     of velest's DBC (the re-quantisation) for every signal.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <numbers>
#include <sstream>

#include "import_test_util.hpp"
#include "velest/drivers/candump.hpp"
#include "velest/drivers/codec.hpp"
#include "velest/drivers/dbc_loader.hpp"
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

void features(const std::string& log, const std::string& truth, const std::string& out, int rate_hz,
              const std::string& config = "") {
  const std::string cmd = bin("tools/features/velest-features") + " --log " + log + " --truth " + truth + " --out " +
                          out + " --rate-hz " + std::to_string(rate_hz) +
                          (config.empty() ? std::string{} : " --config " + config) + " 2>/dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
}

nn::FeatureTable read(const std::string& path) {
  nn::FeatureTable t;
  const auto err = nn::read_feature_file(path, t);
  EXPECT_FALSE(err) << err->message;
  return t;
}

bool same(float a, float b) { return a == b || (std::isnan(a) && std::isnan(b)); }

// The car's own signals: every one but the velocity sensors (a drive lists those as reference_sensors).
std::size_t own_signal_count() {
  return static_cast<std::size_t>(std::count_if(nn::kAllSignals.begin(), nn::kAllSignals.end(),
                                                [](nn::Signal s) { return !nn::is_velocity_sensor(s); }));
}

TEST(ImportRoundTrip, OneRowPerFrameGivesBitIdenticalFeatures) {
  Scratch dir{"roundtrip"};
  const auto car = vi::testing::reference_car();
  const std::string sample = src("test/data/sim/sample");
  const auto m = vi::parse_mapping(kSiMapping, "si.toml");
  vi::export_csv(m, car, {sample + ".log", "", dir.path("team.csv"), 0.0});
  const vi::ImportedDrive d = vi::import_csv(m, car, {dir.path("team.csv")}, 200.0);
  EXPECT_EQ(d.signals.size(), own_signal_count());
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
  // The original grid ends with the simulator's truth (25.000 s); the logger's
  // CSV runs to the last frame of the log (25.04 s): up to 5 rows more.
  ASSERT_LE(b.rows() + off, a.rows() + 5);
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

TEST(ImportCandump, TeamDbcLogReencodedInVelestsDbc) {
  Scratch dir{"candump"};
  const auto car = vi::testing::reference_car();
  const std::string sample = src("test/data/sim/sample");
  // The team's log: the sample drive transcoded into the team's database.
  velest::drivers::CanLayout team{};
  velest::drivers::LayoutLoadError lerr{};
  ASSERT_TRUE(velest::drivers::load_can_layout_files(src("test/data/can/team.dbc").c_str(),
                                                     src("test/data/can/team.map").c_str(), team, lerr))
      << lerr.text();
  {
    velest::drivers::CandumpReader in;
    ASSERT_TRUE(in.open((sample + ".log").c_str()));
    velest::drivers::CandumpWriter out;
    ASSERT_TRUE(out.open(dir.path("team.log").c_str()));
    velest::drivers::Decoder dec;
    velest::drivers::Encoder enc{team};
    velest::drivers::CandumpRecord rec{};
    while (in.next(rec)) {
      if (const auto r = dec.decode(rec.frame); r.ok()) {
        if (const auto f = enc.encode(r.message); f.len != 0) {
          out.write(rec.timestamp_ns, "can0", f);
        }
      }
    }
  }
  // The team's velest configuration: the reference car with [can].dbc and [can].mapping set.
  std::ifstream in{src("app/config/fs-car.toml")};
  std::stringstream ss;
  ss << in.rdbuf();
  std::string toml = ss.str();
  const auto replace = [&toml](const std::string& from, const std::string& to) {
    const auto p = toml.find(from);
    ASSERT_NE(p, std::string::npos) << from;
    toml.replace(p, from.size(), to);
  };
  replace("dbc = \"\"", "dbc = \"" + src("test/data/can/team.dbc") + "\"");
  replace("mapping = \"\"", "mapping = \"" + src("test/data/can/team.map") + "\"");
  replace("weights = \"../../nn/models/rnn1.vnn\"", "weights = \"\"");
  const std::string config = dir.write("team-car.toml", toml);

  const vi::CandumpImport c = vi::import_candump(dir.path("team.log"), config, 200.0, nullptr);
  EXPECT_EQ(c.decode_errors, 0U);
  EXPECT_EQ(c.drive.signals.size(), own_signal_count());
  EXPECT_EQ(c.drive.ref_sensors.size(), 2U);  // the team's optical sensor, no GNSS
  vi::write_drive(c.drive, dir.path("imported"), "train", "", car);
  features(dir.path("team.log"), sample + ".truth.csv", dir.path("team.vfeat"), 200, config);
  features(dir.path("imported.log"), sample + ".truth.csv", dir.path("imp.vfeat"), 200);
  const auto a = read(dir.path("team.vfeat"));
  const auto b = read(dir.path("imp.vfeat"));
  ASSERT_EQ(a.rows(), b.rows());
  // Half a step of velest.dbc, in the features' units (wheel side: motor rpm and N m through the gear ratio).
  const double rpm = std::numbers::pi / 30.0 / car.gear_ratio;
  const std::vector<std::pair<const char*, double>> half{{"imu1_ax", 0.001},
                                                         {"imu1_ay", 0.001},
                                                         {"imu1_yaw_rate", 0.0001},
                                                         {"imu2_ax", 0.0025},
                                                         {"imu2_ay", 0.0025},
                                                         {"imu2_yaw_rate", 0.00025},
                                                         {"torque_fl", 0.005 * 14.0},
                                                         {"torque_rr", 0.005 * 14.0},
                                                         {"wheel_speed_fl", 0.5 * rpm},
                                                         {"wheel_speed_rr", 0.5 * rpm},
                                                         {"steering_angle", 0.00005}};
  for (const auto& [col, tol] : half) {
    const auto ca = a.column(col);
    const auto cb = b.column(col);
    ASSERT_TRUE(ca && cb) << col;
    double worst = 0.0;
    for (std::size_t r = 0; r < a.rows(); ++r) {
      const float x = a.at(r, *ca);
      const float y = b.at(r, *cb);
      ASSERT_EQ(std::isnan(x), std::isnan(y)) << col << " row " << r;
      if (!std::isnan(x)) {
        worst = std::max(worst, std::fabs(static_cast<double>(x) - static_cast<double>(y)));
      }
    }
    EXPECT_LE(worst, tol * (1.0 + 1e-4) + 1e-6) << col;
  }
}

}  // namespace
