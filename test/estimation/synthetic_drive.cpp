#include "synthetic_drive.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "velest/estimation/mkf_model.hpp"

namespace velest::estimation::test {
namespace {

constexpr TimeNs kMs = 1'000'000;

struct Kin {
  double vx, vy, r, ax, ay, rdot, delta;
  std::array<double, kNumWheels> torque;
};

// Smooth speed profile: rest, then a ramp with smoothstep ends, then cruise.
double speed_at(const SyntheticConfig& c, double t, double* dvdt) {
  const double ramp = c.cruise_m_s / c.accel_m_s2;
  const double tr = t - c.standstill_s;
  if (tr <= 0.0) {
    *dvdt = 0.0;
    return 0.0;
  }
  if (tr >= ramp) {
    *dvdt = 0.0;
    return c.cruise_m_s;
  }
  const double s = tr / ramp;
  *dvdt = c.cruise_m_s * 6.0 * s * (1.0 - s) / ramp;
  return c.cruise_m_s * s * s * (3.0 - 2.0 * s);
}

Kin kinematics(const SyntheticConfig& c, const VehicleGeometry& g, double t) {
  const double h = 1e-4;
  auto state = [&](double tt, double* vx, double* vy, double* r) {
    double dv = 0.0;
    *vx = speed_at(c, tt, &dv);
    const double t_corner = c.standstill_s + c.cruise_m_s / c.accel_m_s2;
    const double tc = tt - t_corner;
    *r = tc > 0.0 ? c.yaw_amp_rad_s * std::sin(2.0 * std::numbers::pi * tc / c.yaw_period_s) * std::min(1.0, tc / 1.0)
                  : 0.0;
    *vy = *r * g.lr_m() + c.rear_slip_rad * *r * *vx;
  };
  Kin k{};
  double vx0 = 0, vy0 = 0, r0 = 0, vx1 = 0, vy1 = 0, r1 = 0;
  state(t, &k.vx, &k.vy, &k.r);
  state(t - h, &vx0, &vy0, &r0);
  state(t + h, &vx1, &vy1, &r1);
  const double dvx = (vx1 - vx0) / (2 * h), dvy = (vy1 - vy0) / (2 * h);
  k.rdot = (r1 - r0) / (2 * h);
  k.ax = dvx - k.vy * k.r;
  k.ay = dvy + k.vx * k.r;
  k.delta = k.vx > 0.1 ? std::atan2(k.vy + k.r * g.lf_m(), k.vx) : 0.0;
  // Traction: the longitudinal force m ax shared by the four wheels, plus a small rolling loss.
  for (double& tq : k.torque) {
    tq = (0.25 * c.mass_kg * k.ax + (k.vx > 0.1 ? 10.0 : 0.0)) * g.wheel_radius_m[0];
  }
  return k;
}

}  // namespace

SyntheticDrive make_drive(const SyntheticConfig& c, const VehicleGeometry& g) {
  SyntheticDrive d;
  std::mt19937 rng(c.seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  auto nz = [&](double s) { return c.noise ? s * n01(rng) : 0.0; };
  SlipMapConfig sc;
  sc.mf_b = c.slip_b;
  sc.mf_c = c.slip_c;
  sc.mf_d = c.slip_d;
  sc.mass_kg = c.mass_kg;

  const auto end_ns = static_cast<TimeNs>(c.duration_s * 1e9);
  // Every 1 ms, emit what is due: IMU1 5 ms, IMU2 8 ms, wheels 10 ms, steering 5 ms, optical 10 ms, GNSS 50 ms.
  ImuSample frozen{};
  bool have_frozen = false;
  for (TimeNs t = 0; t <= end_ns; t += kMs) {
    const double ts = static_cast<double>(t) * 1e-9;
    const Kin k = kinematics(c, g, ts);
    if (t % (5 * kMs) == 0) {
      d.truth.push_back(TruthPoint{t, k.vx, k.vy, k.r, k.ax, k.ay});
    }
    for (std::size_t i = 0; i < kNumImus; ++i) {
      const TimeNs period = i == 0 ? 5 * kMs : 8 * kMs;
      if (t % period != 0) {
        continue;
      }
      const Kin m = c.imu_latency_s[i] > 0.0 ? kinematics(c, g, ts - c.imu_latency_s[i]) : k;  // what it measured
      const Vec<2> a = accel_at_point(m.ax, m.ay, m.r, m.rdot, g.imu_m[i]);
      ImuSample s{t, static_cast<ImuId>(i), a(0) + c.bias[i].ax_m_s2 + nz(c.imu_accel_noise),
                  a(1) + c.bias[i].ay_m_s2 + nz(c.imu_accel_noise),
                  m.r + c.bias[i].yaw_rate_rad_s + nz(c.imu_gyro_noise)};
      if (i == 1 && c.imu2_freeze_at_s >= 0.0 && ts >= c.imu2_freeze_at_s) {
        if (!have_frozen) {
          frozen = s;
          frozen.ay_m_s2 += c.imu2_frozen_offset_ay;
          have_frozen = true;
        }
        if (c.imu2_freeze_stops) {
          continue;
        }
        s = frozen;
        s.t_ns = t;
      }
      d.events.emplace_back(s);
    }
    if (t % (5 * kMs) == 0) {
      d.events.emplace_back(SteeringSample{t, k.delta + nz(c.steer_noise)});
    }
    if (t % (10 * kMs) == 0) {
      const std::array<double, kNumWheels> fz = wheel_loads(sc, g.lf_m(), g.lr_m(), g.track_m(), k.vx, k.ax, k.ay);
      for (std::size_t i = 0; i < kNumWheels; ++i) {
        const Vec2 p = g.wheel_m[i];
        const double vpx = k.vx - k.r * p.y, vpy = k.vy + k.r * p.x;
        const double dl = is_front(i) ? k.delta : 0.0;
        const double v_long = std::cos(dl) * vpx + std::sin(dl) * vpy;
        const double sr = slip_ratio_from_torque(sc, k.torque[i], g.wheel_radius_m[i], fz[i]);
        const double omega = v_long * (1.0 + sr) / g.wheel_radius_m[i];
        d.events.emplace_back(
            WheelSample{t, static_cast<Wheel>(i), omega + nz(c.wheel_omega_noise), k.torque[i] + nz(c.torque_noise)});
      }
      const Vec2 p = g.velocity_sensor_m[0];
      d.events.emplace_back(VelocitySample{t, VelocitySource::kOptical, k.vx - k.r * p.y + nz(c.velocity_noise),
                                           k.vy + k.r * p.x + nz(c.velocity_noise)});
    }
    if (t % (50 * kMs) == 0) {
      const Vec2 p = g.velocity_sensor_m[1];
      d.events.emplace_back(VelocitySample{t, VelocitySource::kGnss, k.vx - k.r * p.y + nz(2 * c.velocity_noise),
                                           k.vy + k.r * p.x + nz(2 * c.velocity_noise)});
    }
  }
  return d;
}

std::vector<MkfEstimate> run_filter(const SyntheticDrive& d, MixedKalmanFilter& mkf, std::vector<ZohFrame>* frames) {
  ZeroOrderHold zoh;
  std::vector<MkfEstimate> out;
  out.reserve(d.truth.size());
  std::size_t e = 0;
  for (const TruthPoint& tp : d.truth) {
    while (e < d.events.size()) {
      const TimeNs te = std::visit([](const auto& s) { return s.t_ns; }, d.events[e]);
      if (te > tp.t_ns) {
        break;
      }
      std::visit([&zoh](const auto& s) { zoh.push(s); }, d.events[e]);
      ++e;
    }
    const ZohFrame& f = zoh.tick(tp.t_ns);
    if (frames != nullptr) {
      frames->push_back(f);
    }
    mkf.step(f);
    out.push_back(mkf.estimate());
  }
  return out;
}

Rmse rmse(const SyntheticDrive& d, const std::vector<MkfEstimate>& e, double t0_s) {
  Rmse r;
  std::size_t n = 0;
  for (std::size_t i = 0; i < d.truth.size() && i < e.size(); ++i) {
    if (static_cast<double>(d.truth[i].t_ns) * 1e-9 < t0_s) {
      continue;
    }
    const TruthPoint& t = d.truth[i];
    r.vx += (e[i].vx_m_s - t.vx) * (e[i].vx_m_s - t.vx);
    r.vy += (e[i].vy_m_s - t.vy) * (e[i].vy_m_s - t.vy);
    r.r += (e[i].yaw_rate_rad_s - t.r) * (e[i].yaw_rate_rad_s - t.r);
    r.ax += (e[i].ax_m_s2 - t.ax) * (e[i].ax_m_s2 - t.ax);
    r.ay += (e[i].ay_m_s2 - t.ay) * (e[i].ay_m_s2 - t.ay);
    ++n;
  }
  const double k = n > 0 ? 1.0 / static_cast<double>(n) : 0.0;
  return Rmse{std::sqrt(r.vx * k), std::sqrt(r.vy * k), std::sqrt(r.r * k), std::sqrt(r.ax * k), std::sqrt(r.ay * k)};
}

}  // namespace velest::estimation::test
