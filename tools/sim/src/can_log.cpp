#include "velest/sim/can_log.hpp"

#include <cmath>
#include <stdexcept>

#include "velest/drivers/candump.hpp"
#include "velest/drivers/codec.hpp"
#include "velest/drivers/velest_db.hpp"

namespace velest::sim {

namespace d = velest::drivers;

d::CanFrame to_can_frame(const SensorEvent& e) {
  const auto counter = static_cast<std::uint8_t>(e.seq & 0x0FU);
  const auto& v = e.value;
  auto f = [](double x) { return static_cast<float>(x); };
  d::CanFrame frame{};
  switch (e.stream) {
    case Stream::kImu1:
      frame = d::encode(d::Imu1{.ax_mps2 = f(v[0]), .ay_mps2 = f(v[1]), .yaw_rate_radps = f(v[2])}, counter);
      break;
    case Stream::kImu2:
      frame = d::encode(d::Imu2{.ax_mps2 = f(v[0]), .ay_mps2 = f(v[1]), .yaw_rate_radps = f(v[2])}, counter);
      break;
    case Stream::kInverterFL:
    case Stream::kInverterFR:
    case Stream::kInverterRL:
    case Stream::kInverterRR: {
      const auto inst = static_cast<std::uint8_t>(static_cast<int>(e.stream) - static_cast<int>(Stream::kInverterFL));
      frame = d::encode(d::Inverter{.instance = inst, .motor_speed_rpm = f(v[0]), .motor_torque_nm = f(v[1])}, counter);
      break;
    }
    case Stream::kSteering:
      frame = d::encode(d::Steering{.road_wheel_angle_rad = f(v[0])}, counter);
      break;
    case Stream::kOptical:
      frame = d::encode(d::OpticalVelocity{.vx_mps = f(v[0]), .vy_mps = f(v[1]), .quality_pct = f(v[2])}, counter);
      break;
    case Stream::kGnss:
      frame = d::encode(d::GnssVelocity{.vx_mps = f(v[0]),
                                        .vy_mps = f(v[1]),
                                        .speed_std_mps = f(v[2]),
                                        .fix_type = static_cast<d::GnssFixType>(static_cast<int>(v[3])),
                                        .num_satellites = static_cast<std::uint8_t>(v[4])},
                        counter);
      break;
  }
  if (e.bad_checksum && frame.len > 0) {
    frame.data[frame.len - 1U] = static_cast<std::uint8_t>(~frame.data[frame.len - 1U]);
  }
  return frame;
}

std::size_t write_candump(const std::vector<SensorEvent>& events, double t0_unix_s, const std::string& path,
                          const char* iface) {
  d::CandumpWriter w;
  if (!w.open(path.c_str())) {
    throw std::runtime_error("cannot write " + path);
  }
  const std::int64_t t0_us = std::llround(t0_unix_s * 1e6);
  for (const SensorEvent& e : events) {
    const std::int64_t t_us = t0_us + std::llround(e.t_rx_s * 1e6);
    (void)w.write(t_us * 1000, iface, to_can_frame(e));
  }
  const std::size_t n = w.written();
  if (!w.close()) {
    throw std::runtime_error("write failed: " + path);
  }
  return n;
}

}  // namespace velest::sim
