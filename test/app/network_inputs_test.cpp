// network_inputs() (issue 15): with exactly one inverter silent, the network's
// inputs of that wheel come from its axle partner, its ground speed moved
// across the axle by the yaw rate, and its torque is the partner's; with two
// silent, with no fresh IMU or (front) steering angle, or switched off, the
// held values stay. An inverter never heard counts as silent once the other
// three have been heard for longer than the age limit. The geometry is deliberately lopsided (track, radii) so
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
constexpr std::array<double, 4> kOmega{40.0, 41.0, 42.0, 43.0};
constexpr std::array<double, 4> kTorque{10.0, 12.0, 55.0, 60.0};

const est::ZohFrame& drive(Inputs& in, std::initializer_list<int> silent, bool steering_silent = false,
                           bool imus_silent = false, bool never_heard = false) {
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

// Every sensor but the wheels in `absent` every 5 ms from `from` to `to` (both included), the readings drive()'s; no
// tick.
void bus(Inputs& in, TimeNs from, TimeNs to, std::initializer_list<int> absent) {
  for (TimeNs t = from; t <= to; t += 5 * kMs) {
    for (int w = 0; w < 4; ++w) {
      if (std::find(absent.begin(), absent.end(), w) == absent.end()) {
        const auto i = static_cast<std::size_t>(w);
        in.zoh.push(est::WheelSample{t, static_cast<est::Wheel>(w), kOmega[i], kTorque[i]});
      }
    }
    in.zoh.push(est::ImuSample{t, est::ImuId::kImu1, 1.0, 2.0, 0.50});
    in.zoh.push(est::ImuSample{t, est::ImuId::kImu2, 1.0, 2.0, 0.54});
    in.zoh.push(est::SteeringSample{t, 0.2});
  }
}

// RL from RR, as in ASilentRearWheelGetsItsAxlePartnersSpeedMovedAcrossTheAxle.
void expect_rl_from_rr(const nn::SignalFrame& s) {
  EXPECT_NEAR(at(s, Signal::wheel_speed_rl), (43.0 * 0.225 - 0.52 * 1.20) / 0.240, 1e-4);
  EXPECT_FLOAT_EQ(at(s, Signal::torque_rl), 60.0F);
}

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
    const est::ZohFrame& f = drive(in, {2, 3}, false, false, true);  // two never heard
    EXPECT_EQ(app::network_inputs(f, in.mkf, app::EstimatorConfig{}, in.s).wheel, -1);
    EXPECT_TRUE(std::isnan(at(in.s, Signal::wheel_speed_rl)));
  }
  {
    Inputs in;
    const est::ZohFrame& f = drive(in, {2}, true, false, true);  // never heard, a front one without steering
    EXPECT_EQ(app::network_inputs(f, in.mkf, app::EstimatorConfig{}, in.s).wheel, 2) << "RL needs no steering";
    Inputs front;
    const est::ZohFrame& g = drive(front, {0}, true, false, true);
    EXPECT_EQ(app::network_inputs(g, front.mkf, app::EstimatorConfig{}, front.s).wheel, -1);
    EXPECT_TRUE(std::isnan(at(front.s, Signal::wheel_speed_fl)));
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

// An inverter dead from power-on (never heard) counts as silent once each of
// the other three wheels has been heard for longer than gru_max_input_age_ns:
// measured from their first frames (here the bus comes up at 1 s), not from
// the grid's start; from then on the same substitute as for one gone silent.
TEST(NetworkInputs, AWheelNeverHeardIsSilentOnceTheOthersHaveBeenHeardForLongerThanTheAgeLimit) {
  app::EstimatorConfig cfg;
  ASSERT_EQ(cfg.gru_max_input_age_ns, 50 * kMs);
  Inputs in;
  bus(in, 1000 * kMs, 1050 * kMs, {2});
  EXPECT_EQ(app::network_inputs(in.zoh.tick(1050 * kMs), in.mkf, cfg, in.s).wheel, -1) << "heard for 50 ms: not yet";
  EXPECT_TRUE(std::isnan(at(in.s, Signal::wheel_speed_rl)));
  bus(in, 1055 * kMs, 1055 * kMs, {2});
  const est::ZohFrame& f = in.zoh.tick(1055 * kMs);
  velest::platform::AllocationCounter allocs;
  const app::InputSubstitution sub = app::network_inputs(f, in.mkf, cfg, in.s);
  EXPECT_EQ(allocs.count(), 0U);
  EXPECT_EQ(sub.wheel, 2);
  expect_rl_from_rr(in.s);
  EXPECT_FLOAT_EQ(at(in.s, Signal::wheel_speed_rr), 43.0F);

  // The clock starts with the last of the others: FL first heard at 1030 ms.
  Inputs late_fl;
  bus(late_fl, 1000 * kMs, 1025 * kMs, {0, 2});
  bus(late_fl, 1030 * kMs, 1080 * kMs, {2});
  EXPECT_EQ(app::network_inputs(late_fl.zoh.tick(1080 * kMs), late_fl.mkf, cfg, late_fl.s).wheel, -1);
  bus(late_fl, 1085 * kMs, 1085 * kMs, {2});
  EXPECT_EQ(app::network_inputs(late_fl.zoh.tick(1085 * kMs), late_fl.mkf, cfg, late_fl.s).wheel, 2);

  // The limit is the configuration's.
  cfg.gru_max_input_age_ns = 100 * kMs;
  Inputs slow;
  bus(slow, 1000 * kMs, 1100 * kMs, {2});
  EXPECT_EQ(app::network_inputs(slow.zoh.tick(1100 * kMs), slow.mkf, cfg, slow.s).wheel, -1);
  bus(slow, 1105 * kMs, 1105 * kMs, {2});
  EXPECT_EQ(app::network_inputs(slow.zoh.tick(1105 * kMs), slow.mkf, cfg, slow.s).wheel, 2);
}

// An inverter merely late at power-on has the substitute only until its first
// frame: from the cycle it arrives on, its own readings (fresh, so no
// substitute), and from then on it is a heard wheel like the others (45 ms
// without a frame later: held, not substituted).
TEST(NetworkInputs, ALateWheelHasTheSubstituteOnlyUntilItsFirstFrame) {
  const app::EstimatorConfig cfg;
  Inputs in;
  bus(in, 0, 100 * kMs, {2});
  EXPECT_EQ(app::network_inputs(in.zoh.tick(100 * kMs), in.mkf, cfg, in.s).wheel, 2);
  expect_rl_from_rr(in.s);
  in.zoh.push(est::WheelSample{103 * kMs, est::Wheel::kRL, 30.0, 20.0});
  bus(in, 105 * kMs, 105 * kMs, {2});
  EXPECT_EQ(app::network_inputs(in.zoh.tick(105 * kMs), in.mkf, cfg, in.s).wheel, -1);
  EXPECT_FLOAT_EQ(at(in.s, Signal::wheel_speed_rl), 30.0F);
  EXPECT_FLOAT_EQ(at(in.s, Signal::torque_rl), 20.0F);
  bus(in, 110 * kMs, 148 * kMs, {2});
  EXPECT_EQ(app::network_inputs(in.zoh.tick(148 * kMs), in.mkf, cfg, in.s).wheel, -1);
  EXPECT_FLOAT_EQ(at(in.s, Signal::wheel_speed_rl), 30.0F);
}

}  // namespace
