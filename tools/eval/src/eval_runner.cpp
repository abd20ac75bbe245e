#include "eval_runner.hpp"

#include <cctype>
#include <cmath>
#include <fstream>
#include <string_view>

#include "velest/app/app_config.hpp"
#include "velest/app/frontend.hpp"
#include "velest/drivers/candump.hpp"
#include "velest/drivers/codec.hpp"

namespace velest::eval {

namespace es = velest::estimation;
namespace dr = velest::drivers;

std::string read_config(const std::string& path, RunOptions& opt) {
  std::vector<std::string> errors;
  const app::AppConfig c = app::load_app_config(path, errors);
  if (errors.empty()) {
    errors = app::load_can_layouts(c.can, c.path, opt.layouts);
  }
  if (!errors.empty()) {
    return errors.front();
  }
  const es::MkfMode mode = opt.mkf.mode;
  opt.car = c.car;
  opt.mkf = c.mkf;
  opt.mkf.mode = mode;
  return "";
}

std::optional<double> read_truth_t0(const std::string& truth_csv) {
  std::ifstream in(truth_csv);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] != '#') {
      break;
    }
    const std::size_t k = line.find("t0");
    if (k == std::string::npos) {
      continue;
    }
    std::size_t i = k + 2;
    while (i < line.size() && !(std::isdigit(static_cast<unsigned char>(line[i])) != 0 || line[i] == '-')) {
      ++i;
    }
    if (i < line.size()) {
      try {
        return std::stod(line.substr(i));
      } catch (...) {
        return std::nullopt;
      }
    }
  }
  return std::nullopt;
}

const char* csv_header() noexcept {
  return "t_s,vx_m_s,vy_m_s,yaw_rate_rad_s,ax_m_s2,ay_m_s2,"
         "p_vx_vx,p_vx_vy,p_vx_r,p_vx_ax,p_vx_ay,p_vy_vy,p_vy_r,p_vy_ax,p_vy_ay,p_r_r,p_r_ax,p_r_ay,p_ax_ax,p_ax_ay,"
         "p_ay_ay,"
         "nis_imu1_yaw,nis_imu2_yaw,nis_imu1_acc,nis_imu2_acc,nis_wheel,nis_optical,nis_gnss,"
         "wheel_used,calibration,imu1_health,imu2_health,"
         "imu1_ax_raw,imu1_ay_raw,imu1_r_raw,imu2_ax_raw,imu2_ay_raw,imu2_r_raw,"
         "nis_tyre,grip,valid_vx,valid_vy,valid_yaw_rate,valid_ax,valid_ay,"
         "radius_fl_m,radius_fr_m,radius_rl_m,radius_rr_m,radius_samples,steering_offset_rad,steering_offset_samples";
}

namespace {

constexpr es::TimeNs kUsToNs = 1000;

void write_row(std::FILE* out, es::TimeNs t_rel_ns, const es::MixedKalmanFilter& mkf, const es::ZohFrame& f) {
  const es::MkfEstimate& e = mkf.estimate();
  const es::Covariance& P = mkf.covariance();
  std::fprintf(out, "%.3f,%.6g,%.6g,%.6g,%.6g,%.6g", static_cast<double>(t_rel_ns) * 1e-9, e.vx_m_s, e.vy_m_s,
               e.yaw_rate_rad_s, e.ax_m_s2, e.ay_m_s2);
  for (int i = 0; i < es::kOutputDim; ++i) {
    for (int j = i; j < es::kOutputDim; ++j) {
      std::fprintf(out, ",%.6g", P(i, j));
    }
  }
  const es::MkfStepInfo& s = mkf.last_step();
  for (std::size_t u = 0; u < 7; ++u) {
    if (s.attempted[u]) {
      std::fprintf(out, ",%.5g", s.nis[u]);
    } else {
      std::fputs(",", out);
    }
  }
  std::fprintf(out, ",%d,%d,%d,%d", s.wheel_used, static_cast<int>(e.calibration),
               static_cast<int>(mkf.health(es::MkfSensor::kImu1)), static_cast<int>(mkf.health(es::MkfSensor::kImu2)));
  for (std::size_t i = 0; i < es::kNumImus; ++i) {
    const es::ImuReading& v = f.imu[i].value;
    std::fprintf(out, ",%.5g,%.5g,%.5g", v.ax_m_s2, v.ay_m_s2, v.yaw_rate_rad_s);
  }
  const auto tyre = static_cast<std::size_t>(es::MkfUpdate::kTyre);
  if (s.attempted[tyre]) {
    std::fprintf(out, ",%.5g", s.nis[tyre]);
  } else {
    std::fputs(",", out);
  }
  std::fprintf(out, ",%.4f", e.grip);
  for (const bool v : e.valid) {
    std::fprintf(out, ",%d", v ? 1 : 0);
  }
  for (const double r : e.wheel_radius_m) {
    std::fprintf(out, ",%.6f", r);
  }
  std::fprintf(out, ",%llu,%.6f,%llu\n", static_cast<unsigned long long>(mkf.wheel_radius().samples()),
               e.steering_offset_rad, static_cast<unsigned long long>(mkf.steering_offset().samples()));
}

}  // namespace

std::string run_drive(const RunOptions& opt, std::FILE* out, RunSummary& summary) {
  dr::CandumpReader reader;
  if (!reader.open(opt.log_path.c_str())) {
    return opt.log_path + ": cannot open";
  }
  if (const app::LogLayoutCheck c = app::check_log_layout(opt.log_path, opt.layouts.input); c.mismatch()) {
    return app::log_layout_error(opt.log_path, c, opt.layouts);  // another layout's log (a velest-can-1.0 one)
  }
  reader.report_to(nullptr, opt.log_path.c_str());
  // The app's decode and conversion of bus units into estimator samples (the same code the ECU runs).
  app::FrameInput input{opt.layouts.input, opt.car};
  es::ZeroOrderHold zoh;
  es::MixedKalmanFilter mkf(opt.mkf, opt.car.geometry);

  dr::CandumpCursor cursor{reader};
  if (!cursor.has_next()) {
    return opt.log_path + ": no CAN records";
  }
  const es::TimeNs t0 = opt.t0_unix_s ? static_cast<es::TimeNs>(std::llround(*opt.t0_unix_s * 1e6)) * kUsToNs
                                      : cursor.next_timestamp_ns();
  std::fprintf(out, "# velest-eval-run: %s mode=%s t0_unix_s=%.6f\n", opt.log_path.c_str(),
               opt.mkf.mode == es::MkfMode::kReference ? "reference" : "baseline", static_cast<double>(t0) * 1e-9);
  std::fprintf(out, "%s\n", csv_header());
  // Records before t0 feed the first grid instant.
  for (es::TimeNs k = 0;; ++k) {
    const es::TimeNs t = t0 + k * es::kGridPeriodNs;
    cursor.feed_until(t, [&](const dr::CandumpRecord& r) noexcept {
      ++summary.records;
      summary.inputs += input.push(r.frame, r.timestamp_ns, zoh) != app::InputKind::kNotAnInput ? 1U : 0U;
    });
    const es::ZohFrame& f = zoh.tick(t);
    mkf.step(f);
    write_row(out, t - t0, mkf, f);
    ++summary.steps;
    if (!cursor.has_next()) {
      break;
    }
  }
  summary.malformed_lines = reader.malformed();
  summary.decode_errors = input.decoder().total_errors();
  summary.unknown_ids = input.decoder().unknown_id();
  summary.mkf = mkf.stats();
  summary.zoh = zoh.stats();
  return "";
}

}  // namespace velest::eval
