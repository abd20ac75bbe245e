// velest-features writes exactly the inputs the app feeds its network, so that
// a model is trained on what it will see on the car. The sample drive's IMU2
// freezes at 18 s: from the MKF's freeze detection on, both the app
// ([estimator] gru_substitute_frozen_imu) and velest-features give the network
// IMU1's readings in IMU2's inputs.
//  - The committed RNN-1 stepped offline on the feature file's rows gives the
//    app Estimator's network outputs bit for bit over the whole drive, the
//    frozen part included.
//  - At 100 Hz the rows are the 200 Hz file's even rows (the MKF still steps
//    at the loop's rate, as in the app).
//  - With the substitution switched off in the configuration, the frozen
//    values stay in the file.
//  - One inverter silent ([estimator] gru_substitute_missing_wheel): the same
//    substitute from its axle partner in both, bit for bit; also for one dead
//    from power-on (never heard).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "test_paths.hpp"
#include "velest/app/app_config.hpp"
#include "velest/app/estimator.hpp"
#include "velest/drivers/candump.hpp"
#include "velest/drivers/codec.hpp"
#include "velest/nn/feature_file.hpp"
#include "velest/nn/weights.hpp"

namespace {

namespace app = velest::app;
namespace nn = velest::nn;
using nn::Signal;
using velest::estimation::TimeNs;

std::string src(const std::string& rel) { return velest::test::source_path(rel); }

std::string bin(const std::string& rel) { return velest::test::binary_path(rel); }

class FeaturesMatchApp : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = velest::test::temp_path("features");
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  [[nodiscard]] std::string path(const std::string& f) const { return (dir_ / f).string(); }

  /// velest-features on the sample drive; the table it wrote.
  nn::FeatureTable features(const std::string& out, int rate_hz, const std::string& config = "",
                            const std::string& log = src("test/data/sim/sample.log")) const {
    const std::string cmd = bin("tools/features/velest-features") + " --log " + log + " --truth " +
                            src("test/data/sim/sample.truth.csv") + " --out " + path(out) + " --rate-hz " +
                            std::to_string(rate_hz) + (config.empty() ? std::string{} : " --config " + config) + " 2>" +
                            path(out + ".err");
    EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
    nn::FeatureTable t;
    const auto err = nn::read_feature_file(path(out), t);
    EXPECT_FALSE(err) << (err ? err->message : "");
    return t;
  }

  std::filesystem::path dir_;
};

std::size_t col(const nn::FeatureTable& t, Signal s) {
  const auto c = t.column(nn::name(s));
  EXPECT_TRUE(c.has_value()) << nn::name(s);
  return c.value_or(0);
}

// The sample drive without the frames whose line holds `id` (" 112#") stamped in (from_s, to_s) of the drive, written
// to `out`; how many it cut.
std::size_t cut_frames(const std::string& out_path, const char* id, double from_s, double to_s) {
  std::ifstream in{src("test/data/sim/sample.log")};
  std::ofstream out{out_path};
  const double t0 = 1780308000.0;  // test/data/sim/sample.meta.toml
  std::size_t dropped = 0;
  for (std::string line; std::getline(in, line);) {
    const double t = std::strtod(line.c_str() + 1, nullptr) - t0;
    if (line.find(id) != std::string::npos && t > from_s && t < to_s) {
      ++dropped;
      continue;
    }
    out << line << '\n';
  }
  return dropped;
}

constexpr double kFreezeS = 18.0;  // test/data/sim/sample.meta.toml: freeze:imu2@18.000-end

// The committed RNN-1 stepped offline on the feature file's rows gives the app
// Estimator's (default configuration, the fused policy) network outputs bit
// for bit on `log`; the estimator's counters. The committed RNN-1 was trained on
// the mirror images too, so the app averages it with its mirror image
// (gru_mirror_average): offline, a second network runs on the rows' mirror images.
void expect_network_on_features_equals_apps(const std::string& log_path, const nn::FeatureTable& t,
                                            app::EstimatorCounters& counters) {
  // The app: Estimator with the committed RNN-1 and the default configuration.
  std::vector<std::string> errors;
  const app::AppConfig config = app::load_app_config(app::default_car_file(), errors);
  ASSERT_TRUE(errors.empty()) << errors.front();
  ASSERT_TRUE(config.estimator.gru_substitute_frozen_imu);
  const auto model = std::make_unique<app::GruModel>();
  const std::string weights = src("nn/models/rnn1.vnn");
  ASSERT_FALSE(app::load_gru(weights, 200.0F, *model));
  const auto estimator = std::make_unique<app::Estimator>(config.car, config.mkf, config.estimator, *model);

  // Offline: the same weights stepped on the file's rows (what `velest-nn run` does).
  nn::ModelSpec spec;
  ASSERT_FALSE(nn::load_weights_file(weights, spec));
  const auto offline = std::make_unique<nn::Rnn1>();
  ASSERT_FALSE(offline->load(spec, weights));
  ASSERT_TRUE(spec.mirror_trained && config.estimator.gru_mirror_average);
  const auto offline_mirror = std::make_unique<nn::Rnn1>();
  ASSERT_FALSE(offline_mirror->load(spec, weights));
  std::vector<std::pair<Signal, std::size_t>> cols;
  for (const Signal s : nn::kAllSignals) {
    if (const auto c = t.column(nn::name(s))) {
      cols.emplace_back(s, *c);
    }
  }
  ASSERT_EQ(cols.size(), nn::kSignalCount);

  velest::drivers::CandumpReader log;
  ASSERT_TRUE(log.open(log_path.c_str()));
  velest::drivers::CandumpCursor cursor{log};
  velest::drivers::Decoder dec;
  const TimeNs t0 = static_cast<TimeNs>(std::llround(t.t0_s * 1e6)) * 1000;
  nn::SignalFrame signals{};
  std::array<float, nn::kOutputCount> expect{};
  std::size_t compared = 0;
  for (std::size_t k = 0; k < t.rows(); ++k) {
    const TimeNs now = t0 + static_cast<TimeNs>(k) * velest::estimation::kGridPeriodNs;
    cursor.feed_until(now, [&](const velest::drivers::CandumpRecord& r) noexcept {
      if (const auto d = dec.decode(r.frame); d.ok()) {
        (void)estimator->push(d.message, r.timestamp_ns);
      }
    });
    const app::Estimate& e = estimator->step(now);
    for (const auto& [s, c] : cols) {
      signals[nn::index(s)] = t.at(k, c);
    }
    if (!offline->step(signals, expect)) {
      continue;
    }
    std::array<float, nn::kOutputCount> mirror{};
    ASSERT_TRUE(offline_mirror->step(nn::mirrored(signals), mirror));
    for (const nn::Output o : offline->outputs()) {
      const std::size_t i = nn::index(o);
      expect[i] = 0.5F * (expect[i] + nn::mirror_sign(o) * mirror[i]);
    }
    ASSERT_TRUE(e.gru_ran) << "row " << k;
    for (std::size_t o = 0; o < nn::kOutputCount; ++o) {
      ASSERT_EQ(e.gru[o], static_cast<double>(expect[o])) << "row " << k << " output " << o;
    }
    ++compared;
  }
  EXPECT_GT(compared, t.rows() - 50);
  counters = estimator->counters();
}

TEST_F(FeaturesMatchApp, NetworkOnTheFeatureFileEqualsTheAppsNetworkThroughTheImuFreeze) {
  const nn::FeatureTable t = features("sample.vfeat", 200);
  ASSERT_GT(t.rows(), 4000U);
  app::EstimatorCounters counters;
  expect_network_on_features_equals_apps(src("test/data/sim/sample.log"), t, counters);
  EXPECT_EQ(counters.gru_wheel_substituted, 0U) << "no inverter is silent on the sample drive";
  // The freeze was substituted in both, from shortly after it began to the end.
  const std::uint64_t substituted = counters.gru_imu_substituted;
  const auto frozen_rows = static_cast<std::uint64_t>(static_cast<double>(t.rows()) - kFreezeS * 200.0);
  EXPECT_GT(substituted, frozen_rows - 40);
  EXPECT_LE(substituted, frozen_rows);
  std::size_t equal_imus = 0;
  for (std::size_t k = static_cast<std::size_t>(kFreezeS * 200.0); k < t.rows(); ++k) {
    equal_imus += t.at(k, col(t, Signal::imu2_ay)) == t.at(k, col(t, Signal::imu1_ay)) ? 1U : 0U;
  }
  EXPECT_EQ(equal_imus, substituted);
}

TEST_F(FeaturesMatchApp, HundredHertzRowsAreTheTwoHundredHertzEvenRows) {
  const nn::FeatureTable a = features("a.vfeat", 200);
  const nn::FeatureTable b = features("b.vfeat", 100);
  ASSERT_EQ(a.columns.size(), b.columns.size());
  ASSERT_EQ(b.rows(), (a.rows() + 1) / 2);
  const std::size_t imu2_ay = col(a, Signal::imu2_ay);
  const std::size_t imu1_ay = col(a, Signal::imu1_ay);
  std::size_t substituted = 0;
  for (std::size_t k = 0; k < b.rows(); ++k) {
    for (std::size_t c = 0; c < a.columns.size(); ++c) {
      const float x = a.at(2 * k, c);
      const float y = b.at(k, c);
      ASSERT_TRUE(x == y || (std::isnan(x) && std::isnan(y))) << "row " << k << " column " << a.columns[c].name;
    }
    substituted += b.at(k, imu2_ay) == b.at(k, imu1_ay) && k > 1000 ? 1U : 0U;
  }
  EXPECT_GT(substituted, 0U);
}

// The rear left inverter silent 10-12 s (its frames cut from the sample
// drive): the app and velest-features give the network the same substitute
// (its axle partner's speed moved across the axle, its torque), bit for bit;
// against the simulator's true RL wheel speed the substitute is far closer
// than the held reading the network got before.
TEST_F(FeaturesMatchApp, ASilentInvertersSubstituteIsTheSameInTheFeatureFileAsInTheApp) {
  const std::string cut = path("rl_silent.log");
  ASSERT_GT(cut_frames(cut, " 112#", 10.0, 12.0), 190U);  // Inverter::kIds[2], RL
  const nn::FeatureTable t = features("rl_silent.vfeat", 200, "", cut);
  ASSERT_GT(t.rows(), 4000U);
  app::EstimatorCounters counters;
  expect_network_on_features_equals_apps(cut, t, counters);
  EXPECT_GE(counters.gru_wheel_substituted, 385U);  // 1.95 s at 200 Hz
  EXPECT_LE(counters.gru_wheel_substituted, 395U);

  // The truth's RL wheel speed and torque (the motor's: times the car file's gear ratio on the wheel side, as the
  // network sees it), one row per 5 ms like the feature file's.
  std::vector<std::string> errors;
  const double gear = app::load_app_config(app::default_car_file(), errors).car.gear_ratio;
  ASSERT_TRUE(errors.empty());
  std::ifstream truth{src("test/data/sim/sample.truth.csv")};
  std::string line;
  std::vector<std::string> header;
  std::vector<std::array<double, 2>> rl;  // omega, torque
  std::array<std::size_t, 2> at{};
  while (std::getline(truth, line)) {
    if (line.empty() || line[0] == '#') {
      continue;
    }
    std::stringstream cells{line};
    std::vector<std::string> row;
    for (std::string c; std::getline(cells, c, ',');) {
      row.push_back(c);
    }
    if (header.empty()) {
      header = row;
      for (std::size_t i = 0; i < header.size(); ++i) {
        at[0] = header[i] == "omega_rl_rad_s" ? i : at[0];
        at[1] = header[i] == "torque_rl_Nm" ? i : at[1];
      }
      ASSERT_TRUE(at[0] > 0 && at[1] > 0);
      continue;
    }
    rl.push_back({std::stod(row[at[0]]), gear * std::stod(row[at[1]])});
  }
  ASSERT_GE(rl.size(), t.rows());
  const std::size_t speed = col(t, Signal::wheel_speed_rl);
  const std::size_t torque = col(t, Signal::torque_rl);
  const auto from = static_cast<std::size_t>(10.1 * 200.0);
  const auto to = static_cast<std::size_t>(11.95 * 200.0);
  double sub_speed = 0.0;
  double held_speed = 0.0;
  double sub_torque = 0.0;
  double held_torque = 0.0;
  for (std::size_t k = from; k < to; ++k) {
    const auto sq = [](double x) { return x * x; };
    sub_speed += sq(static_cast<double>(t.at(k, speed)) - rl[k][0]);
    held_speed += sq(static_cast<double>(t.at(from - 30, speed)) - rl[k][0]);  // what the ZOH held before
    sub_torque += sq(static_cast<double>(t.at(k, torque)) - rl[k][1]);
    held_torque += sq(static_cast<double>(t.at(from - 30, torque)) - rl[k][1]);
  }
  const auto n = static_cast<double>(to - from);
  std::printf(
      "RL silent 10-12 s: substitute against the true RL wheel: speed RMS %.2f rad/s (held reading %.2f), torque "
      "%.1f N m (held %.1f)\n",
      std::sqrt(sub_speed / n), std::sqrt(held_speed / n), std::sqrt(sub_torque / n), std::sqrt(held_torque / n));
  EXPECT_LT(std::sqrt(sub_speed / n), 0.25 * std::sqrt(held_speed / n));
  EXPECT_LT(std::sqrt(sub_torque / n), 0.25 * std::sqrt(held_torque / n));
}

// The front right inverter dead from power-on (every frame of it cut from the
// sample drive): never heard, it counts as silent once the other three have
// been heard for longer than gru_max_input_age_ns, and the app and
// velest-features give the network the same substitute from FL (moved across
// the axle along the steered heading), bit for bit, from then to the end.
TEST_F(FeaturesMatchApp, AnInverterDeadFromPowerOnHasTheSameSubstituteInTheFeatureFileAsInTheApp) {
  const std::string cut = path("fr_dead.log");
  ASSERT_GT(cut_frames(cut, " 111#", -1.0, 1e9), 2400U);  // Inverter::kIds[1], FR: every frame
  const nn::FeatureTable t = features("fr_dead.vfeat", 200, "", cut);
  ASSERT_GT(t.rows(), 4000U);
  app::EstimatorCounters counters;
  expect_network_on_features_equals_apps(cut, t, counters);
  EXPECT_GE(counters.gru_wheel_substituted, t.rows() - 30);
  const std::size_t speed = col(t, Signal::wheel_speed_fr);
  std::size_t nan_rows = 0;
  for (std::size_t k = 0; k < t.rows(); ++k) {
    nan_rows += std::isnan(t.at(k, speed)) ? 1U : 0U;
  }
  EXPECT_LE(nan_rows, 30U) << "only the start-up's rows lack FR's speed";
  std::ifstream err{path("fr_dead.vfeat.err")};
  std::stringstream msg;
  msg << err.rdbuf();
  EXPECT_NE(msg.str().find(std::to_string(counters.gru_wheel_substituted) + " with a silent wheel's from its axle"),
            std::string::npos)
      << msg.str();
}

TEST_F(FeaturesMatchApp, WithoutSubstitutionTheFrozenValuesStay) {
  std::ifstream in{app::default_car_file()};
  std::stringstream text;
  text << in.rdbuf();
  std::string cfg = text.str();
  const std::string on = "gru_substitute_frozen_imu = true";
  const auto at = cfg.find(on);
  ASSERT_NE(at, std::string::npos);
  cfg.replace(at, on.size(), "gru_substitute_frozen_imu = false");
  std::ofstream{path("nosub.toml")} << cfg;

  const nn::FeatureTable t = features("nosub.vfeat", 200, path("nosub.toml"));
  const std::size_t imu2_ay = col(t, Signal::imu2_ay);
  const auto from = static_cast<std::size_t>((kFreezeS + 0.1) * 200.0);
  ASSERT_GT(t.rows(), from + 100);
  for (std::size_t k = from; k < t.rows(); ++k) {
    ASSERT_EQ(t.at(k, imu2_ay), t.at(from, imu2_ay)) << "row " << k;
  }
  std::ifstream err{path("nosub.vfeat.err")};
  std::stringstream msg;
  msg << err.rdbuf();
  EXPECT_NE(msg.str().find("0 rows with a frozen IMU's inputs from the other IMU"), std::string::npos) << msg.str();
}

}  // namespace

namespace {

// The velocity sensors are feature columns like the other signals (issue 17):
// the sample drive's optical (100 Hz) and GNSS (20 Hz) vx, vy follow the true
// velocity at the CG to within what the yaw rate adds at their mounts, held
// between samples.
TEST_F(FeaturesMatchApp, TheVelocitySensorsAreFeatureColumns) {
  const nn::FeatureTable t = features("velocity.vfeat", 200);
  const auto vx = t.column("truth.vx");
  const auto vy = t.column("truth.vy");
  ASSERT_TRUE(vx && vy);
  double worst_vx = 0.0;
  double worst_vy = 0.0;
  std::size_t gnss_changes = 0;
  for (std::size_t k = 200; k < t.rows(); ++k) {
    for (const Signal s : {Signal::optical_vx, Signal::gnss_vx}) {
      worst_vx = std::max(worst_vx, std::fabs(static_cast<double>(t.at(k, col(t, s)) - t.at(k, *vx))));
    }
    for (const Signal s : {Signal::optical_vy, Signal::gnss_vy}) {
      worst_vy = std::max(worst_vy, std::fabs(static_cast<double>(t.at(k, col(t, s)) - t.at(k, *vy))));
    }
    gnss_changes += t.at(k, col(t, Signal::gnss_vx)) != t.at(k - 1, col(t, Signal::gnss_vx)) ? 1U : 0U;
  }
  std::printf("velocity sensors against the truth: vx within %.3f m/s, vy within %.3f m/s; GNSS changed %zu times\n",
              worst_vx, worst_vy, gnss_changes);
  EXPECT_LT(worst_vx, 2.5);  // NaN fails too
  EXPECT_LT(worst_vy, 2.5);
  const double seconds = static_cast<double>(t.rows() - 200) / 200.0;
  EXPECT_NEAR(static_cast<double>(gnss_changes), 20.0 * seconds, 2.0 * seconds);  // held between 20 Hz samples
}

}  // namespace
