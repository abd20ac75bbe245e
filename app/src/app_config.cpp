#include "velest/app/app_config.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "velest/drivers/velest_db.hpp"

namespace velest::app {
namespace {

using estimation::TimeNs;

TimeNs ms(ConfigReader& r, std::string_view t, std::string_view k, double lo, double hi, TimeNs fallback) {
  const double v = r.number_or(t, k, lo, hi, static_cast<double>(fallback) * 1e-6);
  return static_cast<TimeNs>(v * 1e6);
}

void read_mkf(ConfigReader& r, estimation::MkfConfig& m) {
  constexpr std::string_view t = "mkf";
  m.mode = estimation::MkfMode::kBaseline;  // the car has no velocity sensor; reference mode is for tools
  m.process.vel_m_s2 = r.number_or(t, "process_vel_m_s2", 1e-4, 100, m.process.vel_m_s2);
  m.process.yaw_acc_rad_s2 = r.number_or(t, "process_yaw_acc_rad_s2", 1e-4, 1000, m.process.yaw_acc_rad_s2);
  m.process.jerk_m_s3 = r.number_or(t, "process_jerk_m_s3", 1e-4, 10000, m.process.jerk_m_s3);
  m.imu[0].accel_m_s2 = r.number_or(t, "imu1_accel_m_s2", 1e-4, 100, m.imu[0].accel_m_s2);
  m.imu[0].gyro_rad_s = r.number_or(t, "imu1_gyro_rad_s", 1e-6, 10, m.imu[0].gyro_rad_s);
  m.imu[1].accel_m_s2 = r.number_or(t, "imu2_accel_m_s2", 1e-4, 100, m.imu[1].accel_m_s2);
  m.imu[1].gyro_rad_s = r.number_or(t, "imu2_gyro_rad_s", 1e-6, 10, m.imu[1].gyro_rad_s);
  m.imu_noise_adapt_s = r.number_or(t, "imu_noise_adapt_s", 0.0, 60.0, m.imu_noise_adapt_s);
  m.imu_latency_s[0] = 1e-3 * r.number_or(t, "imu1_latency_ms", 0.0, 20.0, 1e3 * m.imu_latency_s[0]);
  m.imu_latency_s[1] = 1e-3 * r.number_or(t, "imu2_latency_ms", 0.0, 20.0, 1e3 * m.imu_latency_s[1]);
  m.imu_delay_compensation = r.boolean_or(t, "imu_delay_compensation", m.imu_delay_compensation);
  m.wheel.omega_rad_s = r.number_or(t, "wheel_omega_rad_s", 1e-4, 100, m.wheel.omega_rad_s);
  m.wheel.long_m_s = r.number_or(t, "wheel_long_m_s", 1e-4, 100, m.wheel.long_m_s);
  m.wheel.lat_m_s = r.number_or(t, "wheel_lat_m_s", 1e-4, 100, m.wheel.lat_m_s);
  m.wheel.heading_m_s = r.number_or(t, "wheel_heading_m_s", 1e-4, 100, m.wheel.heading_m_s);
  m.wheel.heading_slip_rel = r.number_or(t, "wheel_heading_slip_rel", 0.0, 100, m.wheel.heading_slip_rel);
  m.wheel.heading_slip_per_rad2 =
      r.number_or(t, "wheel_heading_slip_per_rad2", 0.0, 100, m.wheel.heading_slip_per_rad2);
  m.slip.mf_b = r.number_or(t, "slip_mf_b", 0.1, 100, m.slip.mf_b);
  m.slip.mf_c = r.number_or(t, "slip_mf_c", 0.1, 10, m.slip.mf_c);
  m.slip.mf_d = r.number_or(t, "slip_mf_d", 0.1, 5, m.slip.mf_d);
  m.slip.mass_kg = r.number_or(t, "mass_kg", 10, 5000, m.slip.mass_kg);
  m.slip.cog_height_m = r.number_or(t, "cog_height_m", 0.0, 2.0, m.slip.cog_height_m);
  m.slip.downforce_n_s2_m2 = r.number_or(t, "downforce_n_s2_m2", 0.0, 100, m.slip.downforce_n_s2_m2);
  m.bias.enabled = r.boolean_or(t, "bias_calibration", m.bias.enabled);
  m.staleness.imu_ns[0] = ms(r, t, "stale_imu1_ms", 1, 10000, m.staleness.imu_ns[0]);
  m.staleness.imu_ns[1] = ms(r, t, "stale_imu2_ms", 1, 10000, m.staleness.imu_ns[1]);
  m.staleness.wheel_ns = ms(r, t, "stale_wheel_ms", 1, 10000, m.staleness.wheel_ns);
  m.staleness.steering_ns = ms(r, t, "stale_steering_ms", 1, 10000, m.staleness.steering_ns);
  m.gate_1dof = r.number_or(t, "gate_1dof", 0, 1000, m.gate_1dof);
  m.gate_2dof = r.number_or(t, "gate_2dof", 0, 1000, m.gate_2dof);
  m.model = static_cast<estimation::MkfModel>(
      r.choice_or(t, "model", {"paper", "single_track"}, static_cast<std::size_t>(estimation::MkfModel::kSingleTrack)));
  estimation::MkfTyreConfig& y = m.tyre;
  y.force_n = r.number_or(t, "tyre_force_n", 0.0, 1e5, y.force_n);
  y.force_rel = r.number_or(t, "tyre_force_rel", 0.0, 10.0, y.force_rel);
  y.moment_nm = r.number_or(t, "tyre_moment_nm", 0.0, 1e5, y.moment_nm);
  y.util_max = r.number_or(t, "tyre_util_max", 0.0, 0.999, y.util_max);
  y.vy_prior_m_s = r.number_or(t, "vy_prior_m_s", 1e-3, 1e3, y.vy_prior_m_s);
  y.min_speed_m_s = r.number_or(t, "tyre_min_speed_m_s", 0.1, 50.0, y.min_speed_m_s);
  y.grip_init = r.number_or(t, "grip_init", 0.05, 3.0, y.grip_init);
  y.grip_min = r.number_or(t, "grip_min", 0.05, 3.0, y.grip_min);
  y.grip_max = r.number_or(t, "grip_max", 0.05, 3.0, y.grip_max);
  y.grip_walk = r.number_or(t, "grip_walk", 0.0, 10.0, y.grip_walk);
  for (const char* key : {"grip_slip_rel", "grip_min_force_ratio"}) {
    r.retired(t, key,
              "the grip is a state of the filter, measured by the wheel update; the slip-slope "
              "measurement this key configured is gone (remove it)");
  }
  if (y.grip_min > y.grip_max || y.grip_init < y.grip_min || y.grip_init > y.grip_max) {
    r.fail(t, "grip_init", "grip_min <= grip_init <= grip_max does not hold");
  }
  estimation::WheelRadiusConfig& w = m.wheel_radius;
  w.tau_s = r.number_or(t, "wheel_radius_tau_s", 0.0, 3600.0, w.tau_s);
  w.max_rel = r.number_or(t, "wheel_radius_max_rel", 0.0, 0.2, w.max_rel);
  w.min_speed_m_s = r.number_or(t, "wheel_radius_min_speed_m_s", 1.0, 100.0, w.min_speed_m_s);
  w.max_yaw_rate_rad_s = r.number_or(t, "wheel_radius_max_yaw_rate_rad_s", 0.0, 2.0, w.max_yaw_rate_rad_s);
  w.max_steer_rad = r.number_or(t, "wheel_radius_max_steer_rad", 0.0, 0.5, w.max_steer_rad);
  w.max_force_ratio = r.number_or(t, "wheel_radius_max_force_ratio", 0.0, 1.0, w.max_force_ratio);
  w.max_decel_m_s2 = r.number_or(t, "wheel_radius_max_decel_m_s2", 0.0, 50.0, w.max_decel_m_s2);
  w.prior_rel = r.number_or(t, "wheel_radius_prior_rel", 0.0, 0.2, w.prior_rel);
  w.prior_s = r.number_or(t, "wheel_radius_prior_s", 0.0, 3600.0, w.prior_s);
  w.common_rel = r.number_or(t, "wheel_radius_common_rel", 0.0, 0.2, w.common_rel);
  estimation::SteeringOffsetConfig& so = m.steering_offset;
  so.tau_s = r.number_or(t, "steering_offset_tau_s", 0.0, 86400.0, so.tau_s);
  so.min_speed_m_s = r.number_or(t, "steering_offset_min_speed_m_s", 1.0, 100.0, so.min_speed_m_s);
  so.max_ay_m_s2 = r.number_or(t, "steering_offset_max_ay_m_s2", 0.1, 20.0, so.max_ay_m_s2);
  so.prior_s = r.number_or(t, "steering_offset_prior_s", 0.0, 3600.0, so.prior_s);
  so.max_abs_rad = r.number_or(t, "steering_offset_max_abs_rad", 0.0, 0.2, so.max_abs_rad);
  m.steering_freeze_span_rad = r.number_or(t, "steering_freeze_span_rad", 0.0, 1.0, m.steering_freeze_span_rad);
  m.steering_freeze_max_ay_m_s2 =
      r.number_or(t, "steering_freeze_max_ay_m_s2", 0.1, 50.0, m.steering_freeze_max_ay_m_s2);
  m.steering_freeze_min_repeats = static_cast<std::uint32_t>(
      r.integer_or(t, "steering_freeze_min_repeats", 1, 1000000, m.steering_freeze_min_repeats));
  auto& v = m.validity;
  v.max_std[0] = r.number_or(t, "valid_std_vx_m_s", 0.0, 1e3, v.max_std[0]);
  v.max_std[1] = r.number_or(t, "valid_std_vy_m_s", 0.0, 1e3, v.max_std[1]);
  v.max_std[2] = r.number_or(t, "valid_std_yaw_rate_rad_s", 0.0, 1e3, v.max_std[2]);
  v.max_std[3] = r.number_or(t, "valid_std_ax_m_s2", 0.0, 1e3, v.max_std[3]);
  v.max_std[4] = r.number_or(t, "valid_std_ay_m_s2", 0.0, 1e3, v.max_std[4]);
  v.max_accel_m_s2 = r.number_or(t, "outage_max_accel_m_s2", 0.1, 1e3, v.max_accel_m_s2);
}

// The car's tyres and yaw inertia, for the single-track model ([tyre], every key optional).
void read_tyre(ConfigReader& r, estimation::MkfTyreConfig& y) {
  constexpr std::string_view t = "tyre";
  y.mf_b = r.number_or(t, "mf_b", 0.1, 100.0, y.mf_b);
  y.mf_c = r.number_or(t, "mf_c", 0.1, 5.0, y.mf_c);
  y.mf_d = r.number_or(t, "mf_d", 0.05, 5.0, y.mf_d);
  y.mf_e = r.number_or(t, "mf_e", -10.0, 1.0, y.mf_e);
  y.nominal_load_n = r.number_or(t, "nominal_load_n", 1.0, 1e5, y.nominal_load_n);
  y.load_sensitivity = r.number_or(t, "load_sensitivity", -1.0, 1.0, y.load_sensitivity);
  y.yaw_inertia_kg_m2 = r.number_or(t, "yaw_inertia_kg_m2", 0.1, 1e5, y.yaw_inertia_kg_m2);
  y.long_mf_b = r.number_or(t, "long_mf_b", 0.1, 100, y.long_mf_b);
  y.long_mf_c = r.number_or(t, "long_mf_c", 0.1, 10, y.long_mf_c);
  y.long_mf_d = r.number_or(t, "long_mf_d", 0.1, 5, y.long_mf_d);
}

// A comma-separated list of network outputs (vx, vy, yaw_rate, ax, ay) as one flag per output (Output order); an
// empty string is no output where `empty_ok`.
std::array<bool, nn::kOutputCount> read_outputs(ConfigReader& r, std::string_view t, std::string_view k,
                                                const std::string& fallback, bool empty_ok) {
  const std::string list = r.string_or(t, k, fallback);
  std::array<bool, nn::kOutputCount> on{};
  if (empty_ok && list.empty()) {
    return on;
  }
  for (std::size_t start = 0; start <= list.size();) {
    const std::size_t end = std::min(list.find(',', start), list.size());
    const std::string name = list.substr(start, end - start);
    if (const auto o = nn::output_from_name(name)) {
      on[nn::index(*o)] = true;
    } else {
      r.fail(t, k, "\"" + name + "\" is not one of vx, vy, yaw_rate, ax, ay (comma-separated)");
    }
    start = end + 1;
  }
  return on;
}

std::vector<int> read_cpus(ConfigReader& r) {
  std::vector<int> cpus;
  if (!r.has("realtime", "cpus")) {
    (void)r.string_or("realtime", "cpus", "");
    return cpus;
  }
  const std::string s = r.string("realtime", "cpus");
  if (s.empty()) {
    return cpus;
  }
  if (auto parsed = platform::parse_cpu_list(s)) {
    return *parsed;
  }
  r.fail("realtime", "cpus", "\"" + s + "\" is not a CPU list such as \"1\" or \"2-3\"");
  return cpus;
}

AppConfig read(ConfigReader& r, std::vector<std::string>& errors) {
  AppConfig c;
  c.path = r.origin();
  if (!r.ok()) {
    errors = r.errors();
    return c;
  }
  c.car = read_car(r);
  c.can.interface = r.string_or("can", "interface", c.can.interface);
  c.can.dbc = r.string_or("can", "dbc", "");
  c.can.mapping = r.string_or("can", "mapping", "");
  c.can.rcvbuf_bytes = static_cast<int>(r.integer_or("can", "rcvbuf_kib", 16, 65536, c.can.rcvbuf_bytes / 1024) * 1024);
  read_mkf(r, c.mkf);
  read_tyre(r, c.mkf.tyre);

  constexpr std::string_view e = "estimator";
  std::vector<std::string_view> policies;
  policies.reserve(kOutputPolicies.size());
  for (const OutputPolicy p : kOutputPolicies) {
    policies.emplace_back(policy_name(p));
  }
  c.estimator.policy = kOutputPolicies[r.choice_or(e, "output", policies, 0)];  // the first: the default
  c.estimator.fused_outputs = read_outputs(r, e, "fused_outputs", "vx,vy", false);
  c.estimator.fused_std_network = read_outputs(r, e, "fused_std_network", "vx", true);
  for (const nn::Output o : {nn::Output::vx, nn::Output::vy, nn::Output::yaw_rate, nn::Output::ax, nn::Output::ay}) {
    const std::string out{nn::name(o)};
    double& bound = c.estimator.gru_max_std[nn::index(o)];
    bound = r.number_or(e, "gru_max_std_" + out, 1e-6, 1e6, bound);
    double& fmax = c.estimator.fused_filter_max_std[nn::index(o)];
    fmax = r.number_or(e, "fused_filter_max_std_" + out, 1e-6, 1e6, fmax);
    double& gmax = c.estimator.fused_gate_max_std[nn::index(o)];
    gmax = r.number_or(e, "fused_gate_max_std_" + out, 1e-6, 1e6, gmax);
    double& k = c.estimator.fused_variance_inflation[nn::index(o)];
    k = r.number_or(e, "fused_variance_inflation_" + out, 1.0, 1e6, k);
  }
  c.estimator.fused_reacquire_after = static_cast<std::uint32_t>(
      r.integer_or(e, "fused_reacquire_after", 0, 1000000, c.estimator.fused_reacquire_after));
  c.estimator.gru_input_range_margin = static_cast<float>(
      r.number_or(e, "gru_input_range_margin", -1.0, 100.0, static_cast<double>(c.estimator.gru_input_range_margin)));
  c.estimator.gru_warmup_steps =
      static_cast<std::uint32_t>(r.integer_or(e, "gru_warmup_steps", 0, 100000, c.estimator.gru_warmup_steps));
  c.estimator.gru_max_input_age_ns = ms(r, e, "gru_max_input_age_ms", 1, 10000, c.estimator.gru_max_input_age_ns);
  c.estimator.gru_max_velocity_age_ns =
      ms(r, e, "gru_max_velocity_age_ms", 1, 10000, c.estimator.gru_max_velocity_age_ns);
  c.estimator.gru_substitute_frozen_imu = r.boolean_or(e, "gru_substitute_frozen_imu", true);
  c.estimator.gru_substitute_missing_wheel = r.boolean_or(e, "gru_substitute_missing_wheel", true);
  c.estimator.gru_mirror_average = r.boolean_or(e, "gru_mirror_average", true);
  c.estimator.gru_substituted_std_factor =
      r.number_or(e, "gru_substituted_std_factor", 1.0, 100.0, c.estimator.gru_substituted_std_factor);
  c.diagnostics_every = static_cast<std::uint32_t>(r.integer_or(e, "diagnostics_every", 1, 10000, 20));
  c.max_gap_ns = static_cast<TimeNs>(
      std::llround(r.number_or(e, "max_gap_s", 0.1, 86400.0, static_cast<double>(c.max_gap_ns) * 1e-9) * 1e9));

  c.gru.weights = r.string_or("gru", "weights", "");
  c.gru.precision = static_cast<GruPrecision>(r.choice_or("gru", "precision", {"float", "fixed"}, 0));
  const std::string kernel = r.string_or("gru", "kernel", "auto");
  if (const nn::KernelParse k = nn::parse_kernel(kernel); !k.kernel) {
    r.fail("gru", "kernel", k.error);
  } else {
    c.gru.kernel = *k.kernel;
  }
  for (std::string* file : {&c.gru.weights, &c.can.dbc, &c.can.mapping}) {
    if (!file->empty() && std::filesystem::path{*file}.is_relative()) {
      *file = (std::filesystem::path{c.path}.parent_path() / *file).lexically_normal().string();
    }
  }

  constexpr std::string_view t = "realtime";
  const auto policy_name = r.string_or(t, "policy", "fifo");
  if (const auto p = platform::parse_sched_policy(policy_name)) {
    c.realtime.policy = *p;
  } else {
    r.fail(t, "policy", "\"" + policy_name + "\" is not one of \"fifo\", \"rr\", \"other\"");
  }
  c.realtime.priority = static_cast<int>(r.integer_or(t, "priority", 1, 99, 80));
  c.realtime.cpus = read_cpus(r);
  c.realtime.lock_memory = r.boolean_or(t, "lock_memory", true);
  c.realtime.strict = r.boolean_or(t, "strict", false);

  r.reject_unread();
  errors = r.errors();
  if (c.estimator.policy == OutputPolicy::kGru && c.gru.weights.empty() && errors.empty()) {
    errors.push_back(c.path + ": [estimator].output: \"gru\" needs [gru].weights");
  }
  return c;
}

}  // namespace

AppConfig load_app_config(const std::string& path, std::vector<std::string>& errors) {
  auto r = ConfigReader::from_file(path);
  return read(r, errors);
}

AppConfig parse_app_config(std::string_view text, const std::string& origin, std::vector<std::string>& errors) {
  auto r = ConfigReader::from_string(text, origin);
  return read(r, errors);
}

}  // namespace velest::app
