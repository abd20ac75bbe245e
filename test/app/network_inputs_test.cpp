// network_inputs() (issue 15): with exactly one inverter silent, the network's
// inputs of that wheel come from its axle partner, its ground speed moved
// across the axle by the yaw rate, and its torque is the partner's; with two
// silent, with no fresh IMU or (front) steering angle, or switched off, the
// held values stay. The geometry is deliberately lopsided (track, radii) so
// that a wrong wheel, sign or radius shows.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <initializer_list>

#include "velest/app/estimator.hpp"
#include "velest/estimation/mkf.hpp"
#include "velest/estimation/zoh.hpp"
#include "velest/platform/alloc_counter.hpp"

namespace {

namespace app = velest::app;
namespace est = velest::estimation;
namespace nn = velest::nn;
using est::TimeNs;
using nn::Signal;

constexpr TimeNs kMs = 1'000'000;

est::VehicleGeometry lopsided() {
  est::VehicleGeometry g;
  g.wheel_m = {{{0.80, 0.62}, {0.80, -0.58}, {-0.75, 0.61}, {-0.75, -0.59}}};
  g.wheel_radius_m = {{0.230, 0.235, 0.240, 0.225}};
  return g;
}

struct Inputs {
  est::ZeroOrderHold zoh;
  est::MixedKalmanFilter mkf{est::MkfConfig{}, lopsided()};
  nn::SignalFrame s{};
};

// Every sensor heard at 0 ms (the wheels in `silent` not even then with
// `never_heard`); the wheels in `silent` never again, the others (and the IMUs,
// the steering unless `steering_silent`) every 5 ms up to 200 ms.
const est::ZohFrame& drive(Inputs& in, std::initializer_list<int> silent, bool steering_silent = false,
                           bool imus_silent = false, bool never_heard = false) {
  constexpr std::array<double, 4> kOmega{40.0, 41.0, 42.0, 43.0};
  constexpr std::array<double, 4> kTorque{10.0, 12.0, 55.0, 60.0};
  for (TimeNs t = 0; t <= 200 * kMs; t += 5 * kMs) {
    for (int w = 0; w < 4; ++w) {
      const bool dead = std::find(silent.begin(), silent.end(), w) != silent.end();
      if ((t == 0 && !never_heard) || !dead) {
        const double held = t == 0 && dead ? 1.0 : 0.0;  // a silent wheel's held reading differs from all others
        in.zoh.push(est::WheelSample{t, static_cast<est::Wheel>(w), kOmega[static_cast<std::size_t>(w)] - 30.0 * held,
                                     kTorque[static_cast<std::size_t>(w)] - 5.0 * held});
      }
    }
    if (t == 0 || !imus_silent) {
      in.zoh.push(est::ImuSample{t, est::ImuId::kImu1, 1.0, 2.0, 0.50});
      in.zoh.push(est::ImuSample{t, est::ImuId::kImu2, 1.0, 2.0, 0.54});
    }
    if (t == 0 || !steering_silent) {
      in.zoh.push(est::SteeringSample{t, 0.2});
    }
  }
  return in.zoh.tick(200 * kMs);
}

float at(const nn::SignalFrame& s, Signal x) { return s[nn::index(x)]; }

TEST(NetworkInputs, ASilentRearWheelGetsItsAxlePartnersSpeedMovedAcrossTheAxle) {
  Inputs in;
  const est::ZohFrame& f = drive(in, {2});  // RL
  app::EstimatorConfig cfg;
  velest::platform::AllocationCounter allocs;
  const app::InputSubstitution sub = app::network_inputs(f, in.mkf, cfg, in.s);
  EXPECT_EQ(allocs.count(), 0U);
  EXPECT_EQ(sub.wheel, 2);
  EXPECT_FALSE(sub.imu);
  // RL from RR: ground speed 43 rad/s x 0.225 m, minus r (0.52 rad/s, the IMUs' mean) x (0.61 + 0.59) m; rear: no
  // steering
  const double v = 43.0 * 0.225 - 0.52 * 1.20;
  EXPECT_NEAR(at(in.s, Signal::wheel_speed_rl), v / 0.240, 1e-4);
  EXPECT_FLOAT_EQ(at(in.s, Signal::torque_rl), 60.0F);
  // the others as received
  EXPECT_FLOAT_EQ(at(in.s, Signal::wheel_speed_rr), 43.0F);
  EXPECT_FLOAT_EQ(at(in.s, Signal::wheel_speed_fl), 40.0F);
  EXPECT_FLOAT_EQ(at(in.s, Signal::torque_fr), 12.0F);
}

TEST(NetworkInputs, ASilentFrontWheelAlongItsSteeredHeading) {
  Inputs in;
  const est::ZohFrame& f = drive(in, {1});  // FR
  const app::InputSubstitution sub = app::network_inputs(f, in.mkf, app::EstimatorConfig{}, in.s);
  EXPECT_EQ(sub.wheel, 1);
  // FR from FL: the inner-to-outer speed difference -r (y_FR - y_FL) cos(delta), delta = 0.2 rad
  const double v = 40.0 * 0.230 - 0.52 * (-0.58 - 0.62) * std::cos(0.2);
  EXPECT_NEAR(at(in.s, Signal::wheel_speed_fr), v / 0.235, 1e-4);
  EXPECT_FLOAT_EQ(at(in.s, Signal::torque_fr), 10.0F);
}

TEST(NetworkInputs, NoSubstituteForTwoSilentWheelsNoImuNoSteeringANeverHeardWheelOrSwitchedOff) {
  const auto held = [](const nn::SignalFrame& s) { return at(s, Signal::wheel_speed_rl) == 12.0F; };  // 42 - 30
  {
    Inputs in;
    const est::ZohFrame& f = drive(in, {2, 3});
    EXPECT_EQ(app::network_inputs(f, in.mkf, app::EstimatorConfig{}, in.s).wheel, -1);
    EXPECT_TRUE(held(in.s)) << at(in.s, Signal::wheel_speed_rl);
  }
  {
    Inputs in;
    const est::ZohFrame& f = drive(in, {2}, false, true);
    EXPECT_EQ(app::network_inputs(f, in.mkf, app::EstimatorConfig{}, in.s).wheel, -1);
    EXPECT_TRUE(held(in.s));
  }
  {
    Inputs in;
    const est::ZohFrame& f = drive(in, {0}, true);  // a front wheel needs the steering angle
    EXPECT_EQ(app::network_inputs(f, in.mkf, app::EstimatorConfig{}, in.s).wheel, -1);
    EXPECT_FLOAT_EQ(at(in.s, Signal::wheel_speed_fl), 10.0F);
  }
  {
    Inputs in;
    const est::ZohFrame& f = drive(in, {2});
    app::EstimatorConfig off;
    off.gru_substitute_missing_wheel = false;
    EXPECT_EQ(app::network_inputs(f, in.mkf, off, in.s).wheel, -1);
    EXPECT_TRUE(held(in.s));
  }
  {
    Inputs in;
    const est::ZohFrame& f = drive(in, {2}, false, false, true);  // never heard: as at start-up, no substitute
    EXPECT_EQ(app::network_inputs(f, in.mkf, app::EstimatorConfig{}, in.s).wheel, -1);
    EXPECT_TRUE(std::isnan(at(in.s, Signal::wheel_speed_rl)));
  }
  {
    Inputs in;
    const est::ZohFrame& f = drive(in, {});  // all fresh: nothing to do
    EXPECT_EQ(app::network_inputs(f, in.mkf, app::EstimatorConfig{}, in.s).wheel, -1);
    EXPECT_FLOAT_EQ(at(in.s, Signal::wheel_speed_rl), 42.0F);
  }
}

TEST(NetworkInputs, ASilentWheelWithinTheAgeLimitIsHeldNotSubstituted) {
  Inputs in;
  const est::ZohFrame& f = drive(in, {2});  // RL silent for 200 ms
  app::EstimatorConfig cfg;
  cfg.gru_max_input_age_ns = 250 * kMs;
  EXPECT_EQ(app::network_inputs(f, in.mkf, cfg, in.s).wheel, -1);
  EXPECT_FLOAT_EQ(at(in.s, Signal::wheel_speed_rl), 12.0F);
}

}  // namespace
