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

static_assert(nn::kWheelSpeedSignals.size() == estimation::kNumWheels &&
                  nn::kWheelTorqueSignals.size() == estimation::kNumWheels &&
                  nn::kImuSignals.size() == estimation::kNumImus,
              "nn's per-wheel and per-IMU signal tables are indexed like the ZOH frame's arrays");

void fill_signals(const estimation::ZohFrame& f, nn::SignalFrame& out) noexcept {
  using nn::Signal;
  constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
  const auto put = [&out](Signal s, bool valid, double v) { out[nn::index(s)] = valid ? static_cast<float>(v) : kNaN; };
  for (std::size_t i = 0; i < estimation::kNumImus; ++i) {
    const auto& h = f.imu[i];
    const auto& sig = nn::kImuSignals[i];
    put(sig[nn::kImuAx], h.valid(), h.value.ax_m_s2);
    put(sig[nn::kImuAy], h.valid(), h.value.ay_m_s2);
    put(sig[nn::kImuYawRate], h.valid(), h.value.yaw_rate_rad_s);
  }
  for (std::size_t w = 0; w < estimation::kNumWheels; ++w) {
    const auto& h = f.wheel[w];
    put(nn::kWheelTorqueSignals[w], h.valid(), h.value.torque_nm);
    put(nn::kWheelSpeedSignals[w], h.valid(), h.value.omega_rad_s);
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
