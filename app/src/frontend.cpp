#include "velest/app/frontend.hpp"

#include <limits>
#include <numbers>
#include <variant>

namespace velest::app {

using estimation::ImuId;
using estimation::TimeNs;
using estimation::VelocitySource;
using estimation::Wheel;

namespace {
constexpr double d(float v) noexcept { return static_cast<double>(v); }
}  // namespace

SensorFrontend::SensorFrontend(const CarConfig& car) noexcept
    : rpm_to_wheel_rad_s_{2.0 * std::numbers::pi / 60.0 / car.gear_ratio}, motor_to_wheel_torque_{car.gear_ratio} {}

InputKind SensorFrontend::push(const drivers::Message& msg, TimeNs t_ns, estimation::ZeroOrderHold& zoh) noexcept {
  if (const auto* m = std::get_if<drivers::Imu1>(&msg)) {
    zoh.push(estimation::ImuSample{t_ns, ImuId::kImu1, d(m->ax_mps2), d(m->ay_mps2), d(m->yaw_rate_radps)});
    return InputKind::kSensor;
  }
  if (const auto* m = std::get_if<drivers::Imu2>(&msg)) {
    zoh.push(estimation::ImuSample{t_ns, ImuId::kImu2, d(m->ax_mps2), d(m->ay_mps2), d(m->yaw_rate_radps)});
    return InputKind::kSensor;
  }
  if (const auto* m = std::get_if<drivers::Inverter>(&msg)) {
    if (m->instance >= estimation::kNumWheels) {
      return InputKind::kNotAnInput;
    }
    // Inverter instances are numbered FL, FR, RL, RR like estimation::Wheel.
    zoh.push(estimation::WheelSample{t_ns, static_cast<Wheel>(m->instance), d(m->motor_speed_rpm) * rpm_to_wheel_rad_s_,
                                     d(m->motor_torque_nm) * motor_to_wheel_torque_});
    return InputKind::kSensor;
  }
  if (const auto* m = std::get_if<drivers::Steering>(&msg)) {
    zoh.push(estimation::SteeringSample{t_ns, d(m->road_wheel_angle_rad)});
    return InputKind::kSensor;
  }
  if (const auto* m = std::get_if<drivers::OpticalVelocity>(&msg)) {
    zoh.push(estimation::VelocitySample{t_ns, VelocitySource::kOptical, d(m->vx_mps), d(m->vy_mps)});
    return InputKind::kReference;
  }
  if (const auto* m = std::get_if<drivers::GnssVelocity>(&msg)) {
    zoh.push(estimation::VelocitySample{t_ns, VelocitySource::kGnss, d(m->vx_mps), d(m->vy_mps)});
    return InputKind::kReference;
  }
  return InputKind::kNotAnInput;
}

void fill_signals(const estimation::ZohFrame& f, nn::SignalFrame& out) noexcept {
  using nn::Signal;
  constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
  const auto put = [&out](Signal s, bool valid, double v) { out[nn::index(s)] = valid ? static_cast<float>(v) : kNaN; };
  const auto& i1 = f.imu[estimation::index(ImuId::kImu1)];
  const auto& i2 = f.imu[estimation::index(ImuId::kImu2)];
  put(Signal::imu1_ax, i1.valid(), i1.value.ax_m_s2);
  put(Signal::imu1_ay, i1.valid(), i1.value.ay_m_s2);
  put(Signal::imu1_yaw_rate, i1.valid(), i1.value.yaw_rate_rad_s);
  put(Signal::imu2_ax, i2.valid(), i2.value.ax_m_s2);
  put(Signal::imu2_ay, i2.valid(), i2.value.ay_m_s2);
  put(Signal::imu2_yaw_rate, i2.valid(), i2.value.yaw_rate_rad_s);
  constexpr std::array<Signal, estimation::kNumWheels> kTorque{Signal::torque_fl, Signal::torque_fr, Signal::torque_rl,
                                                               Signal::torque_rr};
  constexpr std::array<Signal, estimation::kNumWheels> kSpeed{Signal::wheel_speed_fl, Signal::wheel_speed_fr,
                                                              Signal::wheel_speed_rl, Signal::wheel_speed_rr};
  for (std::size_t w = 0; w < estimation::kNumWheels; ++w) {
    const auto& h = f.wheel[w];
    put(kTorque[w], h.valid(), h.value.torque_nm);
    put(kSpeed[w], h.valid(), h.value.omega_rad_s);
  }
  put(Signal::steering_angle, f.steering.valid(), f.steering.value.delta_rad);
  const auto& opt = f.velocity[estimation::index(VelocitySource::kOptical)];
  const auto& gnss = f.velocity[estimation::index(VelocitySource::kGnss)];
  put(Signal::optical_vx, opt.valid(), opt.value.vx_m_s);
  put(Signal::optical_vy, opt.valid(), opt.value.vy_m_s);
  put(Signal::gnss_vx, gnss.valid(), gnss.value.vx_m_s);
  put(Signal::gnss_vy, gnss.valid(), gnss.value.vy_m_s);
}

}  // namespace velest::app
