#include "velest/sim/sensors.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

namespace velest::sim {
namespace {

double quantise(double v, double lsb) { return std::round(v / lsb) * lsb; }
double clampd(double v, double lim) { return std::clamp(v, -lim, lim); }
constexpr double kRadPerSToRpm = 60.0 / (2.0 * 3.141592653589793);

bool applies(const Fault& f, Stream st, double t) {
  return (f.stream < 0 || f.stream == static_cast<int>(st)) && t >= f.t_start_s && t < f.t_end_s;
}

}  // namespace

TruthSnapshot lerp(const TruthSnapshot& a, const TruthSnapshot& b, double t_s) {
  const double span = b.t_s - a.t_s;
  const double f = span > 0.0 ? std::clamp((t_s - a.t_s) / span, 0.0, 1.0) : 1.0;
  auto mix = [f](double x, double y) { return x + f * (y - x); };
  TruthSnapshot o;
  o.t_s = t_s;
  o.vx = mix(a.vx, b.vx);
  o.vy = mix(a.vy, b.vy);
  o.r = mix(a.r, b.r);
  o.r_dot = mix(a.r_dot, b.r_dot);
  o.ax = mix(a.ax, b.ax);
  o.ay = mix(a.ay, b.ay);
  o.psi = mix(a.psi, b.psi);
  o.steer = mix(a.steer, b.steer);
  for (std::size_t i = 0; i < kWheels; ++i) {
    o.omega[i] = mix(a.omega[i], b.omega[i]);
    o.motor_torque[i] = mix(a.motor_torque[i], b.motor_torque[i]);
  }
  return o;
}

std::string_view fault_name(FaultKind k) {
  switch (k) {
    case FaultKind::kFreeze:
      return "freeze";
    case FaultKind::kDropout:
      return "dropout";
    case FaultKind::kFrameLoss:
      return "frame_loss";
    case FaultKind::kChecksumBurst:
      return "checksum_burst";
  }
  return "?";
}

std::string fault_label(const Fault& f) {
  std::string s(fault_name(f.kind));
  s += ":";
  s += f.stream < 0 ? std::string("all") : std::string(stream_name(static_cast<Stream>(f.stream)));
  char buf[96];
  if (f.t_end_s >= 1e8) {
    std::snprintf(buf, sizeof buf, "@%.3f-end", f.t_start_s);
  } else {
    std::snprintf(buf, sizeof buf, "@%.3f-%.3f", f.t_start_s, f.t_end_s);
  }
  s += buf;
  if (f.kind == FaultKind::kFrameLoss || f.kind == FaultKind::kChecksumBurst) {
    std::snprintf(buf, sizeof buf, "(p=%.4g)", f.probability);
    s += buf;
  }
  return s;
}

SensorSuite::SensorSuite(const CarParams& car, const SensorSpecs& specs, const Surface& surface, double ambient_C,
                         std::uint64_t seed, std::vector<Fault> faults)
    : car_(car),
      spec_(specs),
      surface_(surface),
      ambient_C_(ambient_C),
      faults_(std::move(faults)),
      rng_{Rng(derive_seed(seed, 1)), Rng(derive_seed(seed, 2)), Rng(derive_seed(seed, 3)),
           Rng(derive_seed(seed, 4)), Rng(derive_seed(seed, 5)), Rng(derive_seed(seed, 6)),
           Rng(derive_seed(seed, 7)), Rng(derive_seed(seed, 8)), Rng(derive_seed(seed, 9))},
      fault_rng_(derive_seed(seed, 100)) {
  Rng setup(derive_seed(seed, 0));
  const std::array<double, kStreams> rates{specs.imu1.rate_hz,     specs.imu2.rate_hz,     specs.inverter_rate_hz,
                                           specs.inverter_rate_hz, specs.inverter_rate_hz, specs.inverter_rate_hz,
                                           specs.steering_rate_hz, specs.optical_rate_hz,  specs.gnss_rate_hz};
  latency_s_ = {specs.imu1.latency_s,     specs.imu2.latency_s,     specs.inverter_latency_s,
                specs.inverter_latency_s, specs.inverter_latency_s, specs.inverter_latency_s,
                specs.steering_latency_s, specs.optical_latency_s,  specs.gnss_latency_s};
  for (std::size_t i = 0; i < kStreams; ++i) {
    Clock& c = clock_[i];
    c.period_s = (1.0 / rates[i]) * (1.0 + 1e-6 * setup.normal(0.0, specs.clock.ppm_sigma));
    c.phase_s = setup.uniform(0.0, c.period_s);
    c.next_s = c.phase_s;
  }
  const std::array<ImuSpec, 2> imu_specs{specs.imu1, specs.imu2};
  const std::array<Point2, 2> pos{car.imu1_pos, car.imu2_pos};
  for (std::size_t k = 0; k < 2; ++k) {
    ImuState& m = imu_[k];
    m.spec = imu_specs[k];
    m.pos = pos[k];
    m.bias0 = {setup.normal(0.0, m.spec.accel_bias_m_s2), setup.normal(0.0, m.spec.accel_bias_m_s2),
               setup.normal(0.0, m.spec.gyro_bias_rad_s)};
    m.temp_coeff = {setup.normal(0.0, m.spec.accel_temp_m_s2_per_C), setup.normal(0.0, m.spec.accel_temp_m_s2_per_C),
                    setup.normal(0.0, m.spec.gyro_temp_rad_s_per_C)};
    m.scale = {setup.normal(0.0, m.spec.scale_error), setup.normal(0.0, m.spec.scale_error),
               setup.normal(0.0, m.spec.scale_error)};
    m.misalign = m.spec.mount_yaw_rad + setup.normal(0.0, m.spec.misalignment_rad);
  }
  for (std::size_t i = 0; i < kWheels; ++i) {
    torque_scale_[i] = setup.normal(0.0, specs.torque_scale_error);
    torque_offset_[i] = setup.normal(0.0, specs.torque_offset_Nm);
  }
  steer_offset_ = specs.steering_offset_mean_rad + setup.normal(0.0, specs.steering_offset_rad);
}

double SensorSuite::sensor_temp_C(double t_s) const {
  // electronics warm up by 12 degC above ambient with a 400 s time constant
  return ambient_C_ + 12.0 * (1.0 - std::exp(-t_s / 400.0));
}

std::array<double, 3> SensorSuite::imu_bias(int imu, double t_s) const {
  const ImuState& m = imu_.at(static_cast<std::size_t>(imu));
  const double dT = sensor_temp_C(t_s) - 25.0;
  return {m.bias0[0] + m.walk[0] + m.temp_coeff[0] * dT, m.bias0[1] + m.walk[1] + m.temp_coeff[1] * dT,
          m.bias0[2] + m.walk[2] + m.temp_coeff[2] * dT};
}

void SensorSuite::imu_values(ImuState& m, Rng& rng, const TruthSnapshot& x, double dt, std::array<double, 5>& v) {
  const ImuSpec& sp = m.spec;
  // specific force at the mounting point (rigid body, planar)
  const double ax = x.ax - x.r_dot * m.pos.y_m - x.r * x.r * m.pos.x_m;
  const double ay = x.ay + x.r_dot * m.pos.x_m - x.r * x.r * m.pos.y_m;
  const double c = std::cos(m.misalign);
  const double s = std::sin(m.misalign);
  const double mx = c * ax + s * ay;
  const double my = -s * ax + c * ay;
  const double walk_a = sp.accel_bias_walk * std::sqrt(dt);
  const double walk_g = sp.gyro_bias_walk * std::sqrt(dt);
  m.walk[0] += rng.normal(0.0, walk_a);
  m.walk[1] += rng.normal(0.0, walk_a);
  m.walk[2] += rng.normal(0.0, walk_g);
  const double dT = sensor_temp_C(x.t_s) - 25.0;
  const double speed = std::hypot(x.vx, x.vy);
  const double vib = 0.3 + 0.7 * std::min(1.0, speed / 10.0);
  const double ca = surface_.vibration_m_s2 * vib;
  const double cg = surface_.vibration_rad_s * vib;
  const double bx = m.bias0[0] + m.walk[0] + m.temp_coeff[0] * dT;
  const double by = m.bias0[1] + m.walk[1] + m.temp_coeff[1] * dT;
  const double bg = m.bias0[2] + m.walk[2] + m.temp_coeff[2] * dT;
  const double fx = mx * (1.0 + m.scale[0]) + bx + rng.normal(0.0, sp.accel_noise_m_s2) + rng.normal(0.0, ca);
  const double fy = my * (1.0 + m.scale[1]) + by + rng.normal(0.0, sp.accel_noise_m_s2) + rng.normal(0.0, ca);
  const double g = x.r * (1.0 + m.scale[2]) + bg + rng.normal(0.0, sp.gyro_noise_rad_s) + rng.normal(0.0, cg);
  v[0] = clampd(quantise(fx, sp.accel_lsb_m_s2), sp.accel_range_m_s2);
  v[1] = clampd(quantise(fy, sp.accel_lsb_m_s2), sp.accel_range_m_s2);
  v[2] = clampd(quantise(g, sp.gyro_lsb_rad_s), sp.gyro_range_rad_s);
}

void SensorSuite::emit(Stream st, const TruthSnapshot& x, double t_sample, std::vector<SensorEvent>& out) {
  const auto si = static_cast<std::size_t>(st);
  Rng& rng = rng_[si];
  SensorEvent e;
  e.stream = st;
  e.t_sample_s = t_sample;
  e.seq = seq_[si]++;
  const double period = clock_[si].period_s;
  switch (st) {
    case Stream::kImu1:
    case Stream::kImu2:
      imu_values(imu_[st == Stream::kImu1 ? 0 : 1], rng, x, period, e.value);
      break;
    case Stream::kInverterFL:
    case Stream::kInverterFR:
    case Stream::kInverterRL:
    case Stream::kInverterRR: {
      const std::size_t w = si - static_cast<std::size_t>(Stream::kInverterFL);
      const double rpm = x.omega[w] * car_.gear_ratio * kRadPerSToRpm + rng.normal(0.0, spec_.encoder_speed_noise_rpm);
      const double a = 1.0 - std::exp(-period / spec_.torque_lag_s);
      torque_lagged_[w] += a * (x.motor_torque[w] - torque_lagged_[w]);
      const double tq =
          torque_lagged_[w] * (1.0 + torque_scale_[w]) + torque_offset_[w] + rng.normal(0.0, spec_.torque_noise_Nm);
      e.value[0] = std::round(rpm);
      e.value[1] = quantise(tq, 0.01);
      break;
    }
    case Stream::kSteering:
      e.value[0] =
          quantise(x.steer + steer_offset_ + rng.normal(0.0, spec_.steering_noise_rad), spec_.steering_lsb_rad);
      break;
    case Stream::kOptical: {
      const Point2 p = car_.optical_pos;
      const double bumpy = 1.0 + 20.0 * surface_.bump_load_rms;
      const double vx = (x.vx - x.r * p.y_m) * (1.0 + rng.normal(0.0, spec_.optical_scale_noise * bumpy));
      const double vy = (x.vy + x.r * p.x_m) * (1.0 + rng.normal(0.0, spec_.optical_scale_noise * bumpy));
      e.value[0] = quantise(vx + rng.normal(0.0, spec_.optical_noise_m_s), 0.001);
      e.value[1] = quantise(vy + rng.normal(0.0, spec_.optical_noise_m_s), 0.001);
      e.value[2] = std::round(
          std::clamp(100.0 - 400.0 * surface_.bump_load_rms - 25.0 * (1.0 - surface_.grip_scale) + rng.normal(0.0, 2.0),
                     0.0, 100.0));
      break;
    }
    case Stream::kGnss: {
      const Point2 p = car_.gnss_pos;
      e.value[0] = quantise(x.vx - x.r * p.y_m + rng.normal(0.0, spec_.gnss_noise_m_s), 0.001);
      e.value[1] = quantise(x.vy + x.r * p.x_m + rng.normal(0.0, spec_.gnss_noise_m_s), 0.001);
      e.value[2] = quantise(spec_.gnss_noise_m_s * (1.0 + 0.3 * rng.uniform()), 0.01);
      e.value[3] = 5.0;  // RTK fixed
      e.value[4] = static_cast<double>(14 + rng.below(5));
      break;
    }
  }
  bool drop = false;
  for (const Fault& f : faults_) {
    if (!applies(f, st, t_sample)) {
      continue;
    }
    switch (f.kind) {
      case FaultKind::kFreeze:
        if (!frozen_valid_[si]) {
          frozen_valid_[si] = true;  // the sample before the window was stored below
        }
        e.value = frozen_[si];
        break;
      case FaultKind::kDropout:
        drop = true;
        break;
      case FaultKind::kFrameLoss:
        drop = drop || fault_rng_.uniform() < f.probability;
        break;
      case FaultKind::kChecksumBurst:
        e.bad_checksum = e.bad_checksum || fault_rng_.uniform() < f.probability;
        break;
    }
  }
  if (!frozen_valid_[si]) {
    frozen_[si] = e.value;
  }
  if (drop) {
    return;
  }
  // ready for the bus after the sensor's latency (+-10 %)
  e.t_rx_s = t_sample + latency_s_[si] * (1.0 + 0.1 * (2.0 * rng.uniform() - 1.0));
  out.push_back(e);
}

void SensorSuite::sample(const TruthSnapshot& a, const TruthSnapshot& b, std::vector<SensorEvent>& out) {
  for (std::size_t i = 0; i < kStreams; ++i) {
    Clock& c = clock_[i];
    while (c.next_s <= b.t_s) {
      const double t = std::max(c.next_s, a.t_s);
      emit(static_cast<Stream>(i), lerp(a, b, t), t, out);
      ++c.k;
      const double nominal = c.phase_s + static_cast<double>(c.k) * c.period_s;
      c.next_s = nominal + std::clamp(rng_[i].normal(0.0, spec_.clock.jitter_s), -0.2 * c.period_s, 0.2 * c.period_s);
    }
  }
  last_t_ = b.t_s;
}

void SensorSuite::finish(std::vector<SensorEvent>& events) {
  // events hold their ready time in t_rx_s; order by it
  std::stable_sort(events.begin(), events.end(), [](const SensorEvent& x, const SensorEvent& y) {
    if (x.t_rx_s != y.t_rx_s) {
      return x.t_rx_s < y.t_rx_s;
    }
    return static_cast<int>(x.stream) < static_cast<int>(y.stream);
  });
  // One bus: when it becomes free, the pending frame with the lowest CAN ID wins the
  // arbitration (Stream order is CAN ID order), ties by ready time.
  auto lower_priority = [](const SensorEvent& x, const SensorEvent& y) {
    if (x.stream != y.stream) {
      return static_cast<int>(x.stream) > static_cast<int>(y.stream);
    }
    return x.t_rx_s > y.t_rx_s;
  };
  std::vector<SensorEvent> pending;  // heap
  std::vector<SensorEvent> out;
  out.reserve(events.size());
  double bus_free = -1.0;
  double last_rx = -1.0;
  std::size_t next = 0;
  while (next < events.size() || !pending.empty()) {
    if (pending.empty() && events[next].t_rx_s > bus_free) {
      bus_free = events[next].t_rx_s;
    }
    while (next < events.size() && events[next].t_rx_s <= bus_free) {
      pending.push_back(events[next++]);
      std::push_heap(pending.begin(), pending.end(), lower_priority);
    }
    std::pop_heap(pending.begin(), pending.end(), lower_priority);
    SensorEvent e = pending.back();
    pending.pop_back();
    const double end = bus_free + spec_.bus_frame_s;
    bus_free = end;
    const double rx = end + std::abs(fault_rng_.normal(0.0, spec_.rx_jitter_s));
    e.t_rx_s = std::max(rx, last_rx + 1e-6);
    last_rx = e.t_rx_s;
    out.push_back(e);
  }
  events.swap(out);
}

}  // namespace velest::sim
