#include "velest/sim/drive.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>

#include "velest/sim/reserved_seeds.hpp"
#include "velest/sim/vehicle.hpp"

namespace velest::sim {
namespace {

struct FileCloser {
  void operator()(std::FILE* f) const {
    if (f != nullptr) {
      (void)std::fclose(f);
    }
  }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

File open_out(const std::string& path) {
  File f(std::fopen(path.c_str(), "wb"));
  if (!f) {
    throw std::runtime_error("cannot write " + path);
  }
  return f;
}

constexpr double kHighSlip_rad = 6.0 * 3.141592653589793 / 180.0;

}  // namespace

std::string_view track_kind_name(TrackKind k) {
  switch (k) {
    case TrackKind::kSkidpad:
      return "skidpad";
    case TrackKind::kAcceleration:
      return "acceleration";
    case TrackKind::kAutocross:
      return "autocross";
    case TrackKind::kCsv:
      return "csv";
    case TrackKind::kFsRules:
      return "fs-rules";
  }
  return "?";
}

Track make_track(const DriveSpec& spec) {
  switch (spec.track) {
    case TrackKind::kSkidpad:
      return make_skidpad();
    case TrackKind::kAcceleration:
      return make_acceleration();
    case TrackKind::kAutocross:
      return make_autocross(spec.track_seed, spec.track_length_m);
    case TrackKind::kCsv:
      return load_track_csv(spec.track_csv);
    case TrackKind::kFsRules:
      return make_fs_rules(spec.track_seed, spec.track_length_m);
  }
  throw std::invalid_argument("unknown track kind");
}

DriveSpec with_variation(DriveSpec d, const CarVariation& v) {
  d.variation = v;
  d.ambient_C = v.ambient_C;
  d.aggression = v.aggression;
  return d;
}

DriveResult run_drive(const DriveSpec& spec, const CarParams& given_car, const SensorSpecs& given_sensors) {
  if (spec.variation &&
      (spec.variation->ambient_C != spec.ambient_C || spec.variation->aggression != spec.aggression)) {
    throw std::invalid_argument("drive " + spec.name + ": the variation's ambient " +
                                std::to_string(spec.variation->ambient_C) + " C and aggression " +
                                std::to_string(spec.variation->aggression) + " differ from the spec's " +
                                std::to_string(spec.ambient_C) + " C and " + std::to_string(spec.aggression) +
                                " (set both with with_variation)");
  }
  const CarParams car = spec.variation ? apply_variation(given_car, *spec.variation) : given_car;
  const SensorSpecs sensors = spec.variation ? apply_variation(given_sensors, *spec.variation) : given_sensors;
  // The truth is the state at the reference car's CoG, the point the ECU's car file calls the CoG:
  // a varied car's own CoG lies ref_dx behind it (an estimator cannot know where the true one is).
  const double ref_dx = car.lf_m() - given_car.lf_m();
  const Track track = make_track(spec);
  const Surface& surf = surface(spec.surface);
  Vehicle veh(car, surf, spec.ambient_C, derive_seed(spec.seed, 0xB0B));
  veh.set_pose(track.x(0), track.y(0), track.heading(0));
  if (spec.variation) {
    veh.set_tyre_temp(spec.variation->tyre_temp_C);
  }
  DriverParams dp;
  dp.aggression = spec.aggression;
  dp.grip_estimate = 1.35 * surf.grip_scale;
  dp.start_delay_s = spec.start_delay_s;
  dp.launch = spec.track == TrackKind::kAcceleration;
  dp.stop_at_s = track.closed() ? spec.duration_s - 1.0 : 1e9;
  Driver driver(car, track, dp);
  SensorSuite suite(car, sensors, surf, spec.ambient_C, spec.seed, spec.faults);

  DriveResult res;
  res.spec = spec;
  res.steering_offset_rad = suite.steering_offset_rad();
  res.track_name = track.name();
  res.track_length_m = track.length_m();
  res.faults = spec.faults;
  const auto steps = static_cast<std::int64_t>(std::llround(spec.duration_s / kSimStep_s));
  const auto per_row = static_cast<std::int64_t>(std::llround(1.0 / (kTruthRate_hz * kSimStep_s)));
  res.truth.reserve(static_cast<std::size_t>(steps / per_row + 2));
  res.events.reserve(static_cast<std::size_t>(spec.duration_s * 1700.0));

  TruthSnapshot prev{};
  bool have_prev = false;
  double finished_at = -1.0;
  double launch_t = -1.0;
  std::array<double, 20> ay_window{};
  std::size_t ay_i = 0;
  double ay_sum = 0.0;
  for (std::int64_t n = 0; n <= steps; ++n) {
    const VehicleState s = veh.state();  // state at t_n
    const VehicleInput in = driver.control(s, veh.outputs(), kSimStep_s);
    veh.step(in, kSimStep_s);  // outputs now belong to t_n
    const VehicleOutputs& o = veh.outputs();
    TruthSnapshot snap;
    snap.t_s = static_cast<double>(n) * kSimStep_s;
    snap.vx = s.vx_m_s;
    snap.vy = s.vy_m_s;
    snap.r = s.r_rad_s;
    snap.r_dot = o.r_dot_rad_s2;
    snap.ax = o.ax_m_s2;
    snap.ay = o.ay_m_s2;
    snap.psi = s.psi_rad;
    snap.steer = s.steer_rad;
    snap.omega = s.omega_rad_s;
    snap.motor_torque = s.motor_torque_Nm;
    if (have_prev) {
      suite.sample(prev, snap, res.events);
    } else {
      // the first instant: streams whose first sample is at t = 0 sample here
      TruthSnapshot before = snap;
      before.t_s = -1e-9;
      suite.sample(before, snap, res.events);
    }
    prev = snap;
    have_prev = true;

    const double v = std::hypot(s.vx_m_s, s.vy_m_s);
    const double beta = v > 0.5 ? std::atan2(s.vy_m_s, s.vx_m_s) : 0.0;
    const double beta_rear = v > 0.5 ? std::atan2(s.vy_m_s - car.lr_m() * s.r_rad_s, s.vx_m_s) : 0.0;
    // figures
    ay_sum += o.ay_m_s2 / static_cast<double>(ay_window.size()) - ay_window[ay_i];
    ay_window[ay_i] = o.ay_m_s2 / static_cast<double>(ay_window.size());
    ay_i = (ay_i + 1) % ay_window.size();
    if ((n % 5) == 0) {
      res.peak_ay_m_s2 = std::max(res.peak_ay_m_s2, std::abs(ay_sum));
    }
    res.max_lateral_error_m = std::max(res.max_lateral_error_m, std::abs(driver.lateral_error_m()));
    if (s.vx_m_s > 3.0) {
      res.peak_beta_rear_rad = std::max(res.peak_beta_rear_rad, std::abs(beta_rear));
    }
    if (driver.phase() == DriverPhase::kLaunch) {
      if (launch_t < 0.0) {
        launch_t = snap.t_s;
      }
      if (snap.t_s - launch_t < 1.5 && s.vx_m_s >= kSlipMinSpeed_m_s) {
        const double mean = 0.25 * (o.kappa[0] + o.kappa[1] + o.kappa[2] + o.kappa[3]);
        res.peak_launch_slip = std::max(res.peak_launch_slip, mean);
      }
      if (res.time_0_100_s < 0.0 && s.vx_m_s >= 100.0 / 3.6) {
        res.time_0_100_s = snap.t_s - launch_t;
      }
    }

    if ((n % per_row) == 0) {
      TruthRow row{};
      row.t_s = snap.t_s;
      row.vx = s.vx_m_s;
      row.vy = s.vy_m_s;
      row.r = s.r_rad_s;
      row.ax = o.ax_m_s2;
      row.ay = o.ay_m_s2;
      row.beta = beta;
      row.beta_rear = beta_rear;
      if (ref_dx != 0.0) {  // rigid body: v_P = v + r x p, a_P = a + r_dot x p - r^2 p, p = (ref_dx, 0)
        row.vy = s.vy_m_s + s.r_rad_s * ref_dx;
        row.ax = o.ax_m_s2 - s.r_rad_s * s.r_rad_s * ref_dx;
        row.ay = o.ay_m_s2 + o.r_dot_rad_s2 * ref_dx;
        row.beta = v > 0.5 ? std::atan2(row.vy, row.vx) : 0.0;
      }
      row.slip = o.kappa;
      row.x = s.x_m;
      row.y = s.y_m;
      row.psi = s.psi_rad;
      if (ref_dx != 0.0) {
        row.x += ref_dx * std::cos(s.psi_rad);
        row.y += ref_dx * std::sin(s.psi_rad);
      }
      std::uint32_t mask = 0;
      switch (driver.phase()) {
        case DriverPhase::kStandstill:
          mask |= kEvStandstill;
          break;
        case DriverPhase::kLaunch:
          mask |= kEvLaunch;
          break;
        case DriverPhase::kDriving:
          mask |= kEvDriving;
          break;
        case DriverPhase::kBraking:
          mask |= kEvBraking;
          break;
        case DriverPhase::kStopped:
          mask |= kEvStopped;
          break;
      }
      if (std::abs(beta_rear) > kHighSlip_rad && s.vx_m_s > 3.0) {
        mask |= kEvHighSlip;
      }
      for (const Fault& f : spec.faults) {
        if (snap.t_s >= f.t_start_s && snap.t_s < f.t_end_s) {
          mask |= kEvFault;
        }
      }
      row.event_mask = mask;
      row.steer = s.steer_rad;
      row.omega = s.omega_rad_s;
      row.motor_torque = s.motor_torque_Nm;
      row.alpha = o.alpha_rad;
      row.fz = o.fz_N;
      row.tyre_temp_C = 0.25 * (s.tyre_temp_C[0] + s.tyre_temp_C[1] + s.tyre_temp_C[2] + s.tyre_temp_C[3]);
      row.sensor_temp_C = suite.sensor_temp_C(snap.t_s);
      row.progress_m = driver.progress_m();
      res.truth.push_back(row);
      // open tracks end 1.5 s after the car has stopped, on a grid point
      if (!track.closed() && driver.finished() && finished_at < 0.0) {
        finished_at = snap.t_s;
      }
      if (finished_at >= 0.0 && snap.t_s >= finished_at + 1.5) {
        break;
      }
    }
  }
  res.duration_s = res.truth.back().t_s;
  // drop frames sampled after the last truth row
  std::erase_if(res.events, [&](const SensorEvent& e) { return e.t_sample_s > res.duration_s; });
  suite.finish(res.events);
  return res;
}

std::string event_names(const DriveResult& r, const TruthRow& row) {
  static constexpr std::array<std::string_view, 6> kNames{"standstill", "launch",  "driving",
                                                          "braking",    "stopped", "high_slip"};
  std::string s;
  for (std::size_t b = 0; b < kNames.size(); ++b) {
    if ((row.event_mask & (1U << b)) != 0U) {
      if (!s.empty()) {
        s += '|';
      }
      s += kNames[b];
    }
  }
  if ((row.event_mask & kEvFault) != 0U) {
    for (const Fault& f : r.faults) {
      if (row.t_s >= f.t_start_s && row.t_s < f.t_end_s) {
        s += '|';
        s += fault_name(f.kind);
        s += ':';
        s += f.stream < 0 ? std::string_view("all") : stream_name(static_cast<Stream>(f.stream));
      }
    }
  }
  return s;
}

std::optional<std::string> reserved_seed_in(const DriveSpec& d) {
  if (is_reserved_seed(d.seed)) {
    return reserved_seed_message("drive " + d.name + "'s seed", d.seed);
  }
  if (uses_track_seed(d.track) && is_reserved_seed(d.track_seed)) {
    return reserved_seed_message("drive " + d.name + "'s track seed", d.track_seed);
  }
  if (d.variation && is_reserved_seed(d.variation->seed)) {
    return reserved_seed_message("drive " + d.name + "'s variation seed", d.variation->seed);
  }
  return std::nullopt;
}

void write_truth_csv(const DriveResult& r, const std::string& path) {
  File f = open_out(path);
  std::FILE* o = f.get();
  const DriveSpec& sp = r.spec;
  std::fprintf(o, "# velest-sim truth v%d\n", kTruthFormatVersion);
  std::fprintf(o, "# drive: %s\n", sp.name.c_str());
  std::fprintf(o, "# seed: %llu\n", static_cast<unsigned long long>(sp.seed));
  if (sp.variation) {
    std::fprintf(o, "# car: velest-fs-varied (variation seed %llu, see the meta file's [variation])\n",
                 static_cast<unsigned long long>(sp.variation->seed));
  } else {
    std::fprintf(o, "# car: %s\n", "velest-fs-reference");
  }
  std::fprintf(o, "# surface: %s\n", std::string(surface(sp.surface).name).c_str());
  std::fprintf(o, "# ambient_C: %.1f\n", sp.ambient_C);
  std::fprintf(o, "# track: %s (%s, %.1f m)\n", r.track_name.c_str(), std::string(track_kind_name(sp.track)).c_str(),
               r.track_length_m);
  std::fprintf(o, "# t0_unix_s: %.6f\n", sp.t0_unix_s);
  std::fprintf(o, "# rate_hz: %.0f\n", kTruthRate_hz);
  std::fprintf(o, "# reserved: %s\n", reserved_seed_in(sp) ? "true" : "false");  // a held-out or benchmark drive
  for (const Fault& ft : r.faults) {
    std::fprintf(o, "# fault: %s\n", fault_label(ft).c_str());
  }
  std::fprintf(
      o,
      "t_s,vx_m_s,vy_m_s,yaw_rate_rad_s,ax_m_s2,ay_m_s2,beta_rad,beta_rear_rad,slip_fl,slip_fr,slip_rl,slip_rr,"
      "x_m,y_m,psi_rad,surface,event,steer_rad,omega_fl_rad_s,omega_fr_rad_s,omega_rl_rad_s,omega_rr_rad_s,"
      "torque_fl_Nm,torque_fr_Nm,torque_rl_Nm,torque_rr_Nm,alpha_fl_rad,alpha_fr_rad,alpha_rl_rad,alpha_rr_rad,"
      "fz_fl_N,fz_fr_N,fz_rl_N,fz_rr_N,tyre_temp_C,sensor_temp_C,progress_m\n");
  const std::string surf(surface(sp.surface).name);
  for (const TruthRow& w : r.truth) {
    const std::string ev = event_names(r, w);
    std::fprintf(o,
                 "%.3f,%.6f,%.6f,%.6f,%.5f,%.5f,%.6f,%.6f,%.5f,%.5f,%.5f,%.5f,%.4f,%.4f,%.6f,%s,%s,%.6f,%.4f,%.4f,%.4f,"
                 "%.4f,%.4f,%.4f,%.4f,%.4f,%.6f,%.6f,%.6f,%.6f,%.1f,%.1f,%.1f,%.1f,%.2f,%.2f,%.2f\n",
                 w.t_s, w.vx, w.vy, w.r, w.ax, w.ay, w.beta, w.beta_rear, w.slip[0], w.slip[1], w.slip[2], w.slip[3],
                 w.x, w.y, w.psi, surf.c_str(), ev.c_str(), w.steer, w.omega[0], w.omega[1], w.omega[2], w.omega[3],
                 w.motor_torque[0], w.motor_torque[1], w.motor_torque[2], w.motor_torque[3], w.alpha[0], w.alpha[1],
                 w.alpha[2], w.alpha[3], w.fz[0], w.fz[1], w.fz[2], w.fz[3], w.tyre_temp_C, w.sensor_temp_C,
                 w.progress_m);
  }
  if (std::fflush(o) != 0) {
    throw std::runtime_error("write failed: " + path);
  }
}

void write_meta(const DriveResult& r, const std::string& path, std::size_t frames_written) {
  File f = open_out(path);
  std::FILE* o = f.get();
  const DriveSpec& sp = r.spec;
  std::fprintf(o, "# velest-sim drive description\nformat_version = %d\n", kTruthFormatVersion);
  std::fprintf(o, "name = \"%s\"\n", sp.name.c_str());
  std::fprintf(o, "split = \"%s\"\n", sp.split.c_str());
  std::fprintf(o, "seed = %llu\n", static_cast<unsigned long long>(sp.seed));
  std::fprintf(o, "reserved = %s\n", reserved_seed_in(sp) ? "true" : "false");
  std::fprintf(o, "track = \"%s\"\ntrack_kind = \"%s\"\ntrack_length_m = %.1f\n", r.track_name.c_str(),
               std::string(track_kind_name(sp.track)).c_str(), r.track_length_m);
  std::fprintf(o, "surface = \"%s\"\nambient_C = %.1f\naggression = %.2f\n",
               std::string(surface(sp.surface).name).c_str(), sp.ambient_C, sp.aggression);
  std::fprintf(o, "duration_s = %.3f\nt0_unix_s = %.6f\nframes = %zu\n", r.duration_s, sp.t0_unix_s, frames_written);
  std::fprintf(o, "peak_ay_g = %.3f\npeak_beta_rear_deg = %.2f\nmax_lateral_error_m = %.2f\n",
               r.peak_ay_m_s2 / kGravity_m_s2, r.peak_beta_rear_rad * 180.0 / 3.141592653589793, r.max_lateral_error_m);
  std::fprintf(o, "steering_sensor_offset_rad = %.6f\n", r.steering_offset_rad);
  std::fprintf(o, "faults = [");
  for (std::size_t i = 0; i < r.faults.size(); ++i) {
    std::fprintf(o, "%s\"%s\"", i == 0 ? "" : ", ", fault_label(r.faults[i]).c_str());
  }
  std::fprintf(o, "]\n");
  if (sp.variation) {
    // %.17g: the values read back exactly
    std::fprintf(o, "\n[variation]\nseed = %llu\n", static_cast<unsigned long long>(sp.variation->seed));
    for (const VariationField& v : variation_fields(*sp.variation)) {
      std::fprintf(o, "%s = %.17g\n", std::string(v.name).c_str(), v.value);
    }
  }
  if (std::fflush(o) != 0) {
    throw std::runtime_error("write failed: " + path);
  }
}

}  // namespace velest::sim
