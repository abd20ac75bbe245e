// A reduced model, as a team trains it on its own car's logs (one IMU, wheel
// speeds, steering -> vx, vy at 100 Hz), loaded and run by the app's
// Estimator: the 200 Hz loop steps it every 2nd cycle on exactly the inputs
// that velest-features samples at 100 Hz, the states it does not estimate
// come from the MKF, and the estimate's source says FUSED.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <memory>
#include <random>

#include "import_test_util.hpp"
#include "sample_drive.hpp"
#include "velest/app/estimator.hpp"
#include "velest/drivers/candump.hpp"
#include "velest/drivers/codec.hpp"
#include "velest/drivers/dbc_loader.hpp"
#include "velest/nn/weights.hpp"

namespace {

namespace app = velest::app;
namespace nn = velest::nn;
using nn::Output;
using nn::Signal;
using testing::HasSubstr;
using velest::estimation::TimeNs;
using velest::import::testing::Scratch;
using velest::import::testing::src;

const std::vector<Signal> kInputs{Signal::imu1_ax,        Signal::imu1_ay,        Signal::imu1_yaw_rate,
                                  Signal::wheel_speed_fl, Signal::wheel_speed_fr, Signal::wheel_speed_rl,
                                  Signal::wheel_speed_rr, Signal::steering_angle};

nn::ModelSpec make_spec(const std::vector<Output>& outputs, float rate_hz) {
  std::mt19937 rng{7};
  std::normal_distribution<float> w{0.0F, 0.15F};
  nn::ModelSpec s;
  s.activation = nn::Activation::leaky_relu;
  s.leaky_slope = 0.2F;
  s.sample_rate_hz = rate_hz;
  s.inputs = kInputs;
  s.outputs = outputs;
  const std::size_t n_in = kInputs.size();
  const std::size_t n_out = outputs.size();
  constexpr std::size_t kH = 64;
  s.input_mean.assign(n_in, 0.0F);
  s.input_std = {3.0F, 3.0F, 0.5F, 40.0F, 40.0F, 40.0F, 40.0F, 0.1F};
  s.output_mean.assign(n_out, 5.0F);
  s.output_std.assign(n_out, 2.0F);
  nn::GruLayerWeights l;
  l.input_size = n_in;
  l.hidden_size = kH;
  const auto fill = [&](std::vector<float>& v, std::size_t n) {
    v.resize(n);
    for (float& x : v) {
      x = w(rng);
    }
  };
  fill(l.w_ih, 3 * kH * n_in);
  fill(l.w_hh, 3 * kH * kH);
  fill(l.b_ih, 3 * kH);
  fill(l.b_hh, 3 * kH);
  s.layers.push_back(l);
  fill(s.dense_w, n_out * kH);
  fill(s.dense_b, n_out);
  return s;
}

std::string write_model(const Scratch& dir, const std::string& name, const nn::ModelSpec& spec) {
  const auto bytes = nn::serialize_weights(spec);
  std::ofstream out{dir.path(name), std::ios::binary};
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  return dir.path(name);
}

using Frames = velest::test::SampleDrive;
const Frames& sample() { return velest::test::sample_drive(); }

TEST(ReducedModel, Decimation) {
  EXPECT_EQ(app::gru_decimation(200.0F, 200.0F), 1U);
  EXPECT_EQ(app::gru_decimation(100.0F, 200.0F), 2U);
  EXPECT_EQ(app::gru_decimation(50.0F, 200.0F), 4U);
  EXPECT_EQ(app::gru_decimation(150.0F, 200.0F), 0U);
  EXPECT_EQ(app::gru_decimation(400.0F, 200.0F), 0U);
}

TEST(ReducedModel, RefusedWithAMessageNamingWhatIsMissing) {
  Scratch dir{"refused"};
  const auto model = std::make_unique<app::GruModel>();
  const auto err = app::load_gru(write_model(dir, "m150.vnn", make_spec({Output::vy}, 150.0F)), 200.0F, *model);
  ASSERT_TRUE(err);
  EXPECT_THAT(*err, HasSubstr("150"));
  const auto spec = make_spec({Output::vy}, 100.0F);
  const auto missing = nn::check_runnable(spec, nn::SignalSet::all().erase(Signal::steering_angle), 100.0F, "m.vnn");
  ASSERT_TRUE(missing);
  EXPECT_THAT(missing->message, HasSubstr("steering_angle"));
}

// A car whose DBC mapping leaves the torques out cannot build them: a model
// that needs them is refused, naming them (they would otherwise decode as 0).
TEST(ReducedModel, SignalsTheCarsDbcCannotBuildAreNamed) {
  const nn::SignalSet all = app::signals_of(velest::drivers::default_layout());
  for (const auto& info : nn::kSignals) {
    EXPECT_TRUE(all.contains(info.signal)) << info.name;
  }
  std::ifstream in{src("test/data/can/team.map")};
  std::string map;
  for (std::string line; std::getline(in, line);) {
    if (line.find("motor_torque_nm") == std::string::npos) {
      map += line + "\n";
    }
  }
  Scratch dir{"no_torque"};
  velest::drivers::CanLayout layout{};
  velest::drivers::LayoutLoadError lerr{};
  ASSERT_TRUE(velest::drivers::load_can_layout_files(src("test/data/can/team.dbc").c_str(),
                                                     dir.write("no_torque.map", map).c_str(), layout, lerr))
      << lerr.text();
  const nn::SignalSet team = app::signals_of(layout);
  EXPECT_FALSE(team.contains(Signal::torque_rl));
  EXPECT_TRUE(team.contains(Signal::wheel_speed_rl));
  EXPECT_TRUE(team.contains(Signal::imu2_yaw_rate));
  nn::ModelSpec spec = make_spec({Output::vy}, 200.0F);
  spec.inputs[0] = Signal::torque_rl;
  spec.inputs[1] = Signal::torque_rr;
  const auto model = std::make_unique<app::GruModel>();
  const std::string path = write_model(dir, "torque.vnn", spec);
  const auto err = app::load_gru(path, 200.0F, *model, app::GruPrecision::kFloat, team);
  ASSERT_TRUE(err);
  EXPECT_THAT(*err, HasSubstr("cannot build: torque_rl, torque_rr"));
  EXPECT_TRUE(std::holds_alternative<std::monostate>(*model));
  EXPECT_FALSE(app::load_gru(path, 200.0F, *model, app::GruPrecision::kFloat, all));
}

TEST(ReducedModel, HundredHertzVxVyModelInTheTwoHundredHertzLoop) {
  Scratch dir{"reduced"};
  const nn::ModelSpec spec = make_spec({Output::vx, Output::vy}, 100.0F);
  const std::string path = write_model(dir, "team.vnn", spec);
  const auto model = std::make_unique<app::GruModel>();
  const auto err = app::load_gru(path, 200.0F, *model);
  ASSERT_FALSE(err) << *err;
  ASSERT_TRUE(std::holds_alternative<nn::Rnn1>(*model));

  const velest::app::CarConfig car = velest::import::testing::reference_car();
  app::EstimatorConfig cfg;
  cfg.policy = app::OutputPolicy::kGruWithFallback;
  const auto estimator = std::make_unique<app::Estimator>(car, velest::estimation::MkfConfig{}, cfg, *model);

  // The offline reference: what velest-features + `velest-nn run` do at 100 Hz.
  const auto offline = std::make_unique<nn::Rnn1>();
  ASSERT_FALSE(offline->load(spec, path));
  velest::drivers::Decoder offline_dec;
  app::SensorFrontend offline_fe{car};
  velest::estimation::ZeroOrderHold offline_zoh;
  nn::SignalFrame signals{};
  std::array<float, nn::kOutputCount> expect{};

  velest::drivers::Decoder dec;
  const Frames& f = sample();
  std::size_t next = 0;
  std::size_t checked = 0;
  std::size_t fused = 0;
  constexpr std::size_t kCycles = 4000;  // 20 s
  for (std::size_t k = 0; k < kCycles; ++k) {
    const TimeNs t = f.t0 + static_cast<TimeNs>(k) * velest::estimation::kGridPeriodNs;
    for (; next < f.frames.size() && f.frames[next].timestamp_ns <= t; ++next) {
      const auto& rec = f.frames[next];
      if (const auto r = dec.decode(rec.frame); r.ok()) {
        (void)estimator->push(r.message, rec.timestamp_ns);
      }
      if (const auto r = offline_dec.decode(rec.frame); r.ok()) {
        (void)offline_fe.push(r.message, rec.timestamp_ns, offline_zoh);
      }
    }
    const app::Estimate& e = estimator->step(t);
    if (k % 2 == 0) {
      app::fill_signals(offline_zoh.tick(t), signals);
      if (offline->step(signals, expect)) {
        ASSERT_EQ(e.gru[0], static_cast<double>(expect[0])) << "cycle " << k;
        ASSERT_EQ(e.gru[1], static_cast<double>(expect[1])) << "cycle " << k;
        ++checked;
      }
    } else {
      EXPECT_EQ(e.gru[0], static_cast<double>(expect[0])) << "held between network steps, cycle " << k;
    }
    EXPECT_TRUE(std::isnan(e.gru[2]) && std::isnan(e.gru[3]) && std::isnan(e.gru[4]));
    if (e.gru_usable) {
      // vx, vy from the network; yaw rate, ax, ay (and their std) from the MKF; the source says so.
      EXPECT_EQ(e.source, velest::drivers::EstimatorSource::kFused);
      EXPECT_EQ(e.value[0], e.gru[0]);
      EXPECT_EQ(e.value[1], e.gru[1]);
      EXPECT_EQ(e.value[2], e.mkf[2]);
      EXPECT_EQ(e.value[4], e.mkf[4]);
      EXPECT_TRUE(std::isnan(e.std_dev[1]));
      EXPECT_TRUE(std::isfinite(e.std_dev[2]));
      ++fused;
    }
  }
  EXPECT_GT(checked, kCycles / 2 - 50);
  EXPECT_EQ(estimator->counters().gru_steps, checked);
  // Warm-up is 200 network steps = 400 cycles at 100 Hz.
  EXPECT_GT(fused, kCycles - 400 - 100);
  EXPECT_LE(fused, kCycles - 400);
}

// The policy these tests are about (the default is now kFused).
app::EstimatorConfig gru_with_fallback() {
  app::EstimatorConfig c;
  c.policy = app::OutputPolicy::kGruWithFallback;
  return c;
}

TEST(ReducedModel, FixedPointRunsAtTheModelsRateToo) {
  Scratch dir{"fixed"};
  const std::string path = write_model(dir, "team.vnn", make_spec({Output::vy}, 100.0F));
  const auto model = std::make_unique<app::GruModel>();
  ASSERT_FALSE(app::load_gru(path, 200.0F, *model, app::GruPrecision::kFixed));
  ASSERT_TRUE(std::holds_alternative<nn::FixedRnn1>(*model));
  const auto estimator = std::make_unique<app::Estimator>(velest::import::testing::reference_car(),
                                                          velest::estimation::MkfConfig{}, gru_with_fallback(), *model);
  velest::drivers::Decoder dec;
  const Frames& f = sample();
  std::size_t next = 0;
  for (std::size_t k = 0; k < 1000; ++k) {
    const TimeNs t = f.t0 + static_cast<TimeNs>(k) * velest::estimation::kGridPeriodNs;
    for (; next < f.frames.size() && f.frames[next].timestamp_ns <= t; ++next) {
      if (const auto r = dec.decode(f.frames[next].frame); r.ok()) {
        (void)estimator->push(r.message, f.frames[next].timestamp_ns);
      }
    }
    (void)estimator->step(t);
  }
  EXPECT_EQ(estimator->counters().gru_steps + estimator->counters().gru_refused_input, 500U);
  EXPECT_EQ(estimator->estimate().source, velest::drivers::EstimatorSource::kFused);
}

TEST(ReducedModel, AModelWithEveryOutputStillSaysGru) {
  Scratch dir{"full"};
  const std::string path = write_model(
      dir, "full.vnn", make_spec({Output::vx, Output::vy, Output::yaw_rate, Output::ax, Output::ay}, 200.0F));
  const auto model = std::make_unique<app::GruModel>();
  ASSERT_FALSE(app::load_gru(path, 200.0F, *model));
  const auto estimator = std::make_unique<app::Estimator>(velest::import::testing::reference_car(),
                                                          velest::estimation::MkfConfig{}, gru_with_fallback(), *model);
  velest::drivers::Decoder dec;
  const Frames& f = sample();
  std::size_t next = 0;
  app::Estimate last{};
  for (std::size_t k = 0; k < 600; ++k) {
    const TimeNs t = f.t0 + static_cast<TimeNs>(k) * velest::estimation::kGridPeriodNs;
    for (; next < f.frames.size() && f.frames[next].timestamp_ns <= t; ++next) {
      if (const auto r = dec.decode(f.frames[next].frame); r.ok()) {
        (void)estimator->push(r.message, f.frames[next].timestamp_ns);
      }
    }
    last = estimator->step(t);
  }
  // Every cycle a network cycle at 200 Hz (refused only before every input had reported).
  EXPECT_EQ(estimator->counters().gru_steps + estimator->counters().gru_refused_input, 600U);
  EXPECT_TRUE(last.gru_usable);
  EXPECT_EQ(last.source, velest::drivers::EstimatorSource::kGru);
}

}  // namespace
