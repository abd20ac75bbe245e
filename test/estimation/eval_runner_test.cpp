// tools/eval's runner end to end: a synthetic drive encoded into a candump log
// through the CAN layer, decoded, converted, held and filtered, against the
// same drive fed to the filter directly and against its ground truth. Also
// writes the drive and its truth file for the Python evaluation test.
#include "eval_runner.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "synthetic_drive.hpp"
#include "test_paths.hpp"
#include "velest/drivers/candump.hpp"
#include "velest/drivers/codec.hpp"

namespace ve = velest::estimation;
namespace vt = velest::estimation::test;
namespace dr = velest::drivers;

namespace {

constexpr double kT0 = 1'767'225'600.0;  // 2026-01-01 00:00:00 UTC
constexpr double kGear = 14.0;

std::string out_dir() {
  std::filesystem::path p = velest::test::binary_path("test-eval");
  std::filesystem::create_directories(p);
  return p.string();
}

void write_log(const vt::SyntheticDrive& d, const std::string& path) {
  dr::CandumpWriter w;
  ASSERT_TRUE(w.open(path.c_str()));
  dr::Encoder enc;
  const auto t0_ns = static_cast<std::int64_t>(kT0) * 1'000'000'000;
  for (const vt::SensorEvent& ev : d.events) {
    dr::CanFrame f{};
    std::int64_t t = 0;
    if (const auto* im = std::get_if<ve::ImuSample>(&ev)) {
      t = im->t_ns;
      if (im->imu == ve::ImuId::kImu1) {
        f = enc.encode(dr::Imu1{static_cast<float>(im->ax_m_s2), static_cast<float>(im->ay_m_s2),
                                static_cast<float>(im->yaw_rate_rad_s)});
      } else {
        f = enc.encode(dr::Imu2{static_cast<float>(im->ax_m_s2), static_cast<float>(im->ay_m_s2),
                                static_cast<float>(im->yaw_rate_rad_s)});
      }
    } else if (const auto* wh = std::get_if<ve::WheelSample>(&ev)) {
      t = wh->t_ns;
      dr::Inverter m;
      m.instance = static_cast<std::uint8_t>(wh->wheel);
      m.motor_speed_rpm = static_cast<float>(wh->omega_rad_s * kGear * 60.0 / (2.0 * std::numbers::pi));
      m.motor_torque_nm = static_cast<float>(wh->torque_nm / kGear);
      f = enc.encode(m);
    } else if (const auto* st = std::get_if<ve::SteeringSample>(&ev)) {
      t = st->t_ns;
      f = enc.encode(dr::Steering{static_cast<float>(st->delta_rad)});
    } else if (const auto* s = std::get_if<ve::VelocitySample>(&ev)) {
      t = s->t_ns;
      if (s->source == ve::VelocitySource::kOptical) {
        f = enc.encode(dr::OpticalVelocity{static_cast<float>(s->vx_m_s), static_cast<float>(s->vy_m_s), 100.0F});
      } else {
        dr::GnssVelocity g{};
        g.vx_mps = static_cast<float>(s->vx_m_s);
        g.vy_mps = static_cast<float>(s->vy_m_s);
        g.speed_std_mps = 0.05F;
        g.num_satellites = 12;
        f = enc.encode(g);
      }
    }
    ASSERT_TRUE(w.write(t0_ns + t, "can0", f));
  }
  ASSERT_TRUE(w.close());
}

void write_truth(const vt::SyntheticDrive& d, const vt::SyntheticConfig& c, const std::string& path) {
  std::ofstream o(path);
  o << "# synthetic kinematic drive written by test_eval_runner\n";
  o << "# t0_unix_s = " << std::fixed << kT0 << "\n";
  o << "t_s,vx_m_s,vy_m_s,yaw_rate_rad_s,ax_m_s2,ay_m_s2,beta_rad,beta_rear_rad,x_m,y_m,psi_rad,surface,event\n";
  double x = 0, y = 0, psi = 0;
  const double lr = ve::VehicleGeometry{}.lr_m();
  for (const vt::TruthPoint& p : d.truth) {
    const double ts = static_cast<double>(p.t_ns) * 1e-9;
    const double beta = p.vx > 0.5 ? std::atan2(p.vy, p.vx) : 0.0;
    const double beta_rear = p.vx > 0.5 ? std::atan2(p.vy - p.r * lr, p.vx) : 0.0;
    std::string event = "";
    if (c.imu2_freeze_at_s >= 0 && std::fabs(ts - c.imu2_freeze_at_s) < 0.0025) {
      event = "imu2_freeze";
    }
    char buf[256];
    std::snprintf(buf, sizeof buf, "%.3f,%.5f,%.5f,%.5f,%.4f,%.4f,%.5f,%.5f,%.3f,%.3f,%.5f,flat,%s\n", ts, p.vx, p.vy,
                  p.r, p.ax, p.ay, beta, beta_rear, x, y, psi, event.c_str());
    o << buf;
    x += 0.005 * (std::cos(psi) * p.vx - std::sin(psi) * p.vy);
    y += 0.005 * (std::sin(psi) * p.vx + std::cos(psi) * p.vy);
    psi += 0.005 * p.r;
  }
}

std::vector<std::vector<double>> read_csv(const std::string& path, std::string* header) {
  std::ifstream in(path);
  std::string line;
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') {
      continue;
    }
    if (header->empty()) {
      *header = line;
      continue;
    }
    std::vector<double> r;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) {
      r.push_back(cell.empty() ? std::nan("") : std::stod(cell));
    }
    rows.push_back(r);
  }
  return rows;
}

}  // namespace

TEST(EvalRunner, ReadsTheCarConfiguration) {
  velest::eval::RunOptions opt;
  opt.mkf.mode = velest::estimation::MkfMode::kReference;
  EXPECT_EQ(velest::eval::read_config(velest::test::source_path("app/config/fs-car.toml"), opt), "");
  EXPECT_DOUBLE_EQ(opt.car.gear_ratio, 14.0);
  EXPECT_DOUBLE_EQ(opt.car.geometry.wheel_m[3].y, -0.6);
  EXPECT_DOUBLE_EQ(opt.car.geometry.imu_m[1].x, -0.35);
  EXPECT_EQ(opt.mkf.mode, velest::estimation::MkfMode::kReference);
  EXPECT_NE(velest::eval::read_config("/nonexistent.toml", opt), "");
}

TEST(EvalRunner, CandumpLogThroughTheCanLayerMatchesDirectFiltering) {
  vt::SyntheticConfig sc;
  sc.duration_s = 30.0;
  sc.rear_slip_rad = 0.05;
  sc.imu2_freeze_at_s = 24.0;
  sc.imu2_frozen_offset_ay = 3.0;
  const vt::SyntheticDrive d = vt::make_drive(sc);
  const std::string dir = out_dir();
  const std::string log = dir + "/synthetic.log", truth = dir + "/synthetic.truth.csv";
  write_log(d, log);
  write_truth(d, sc, truth);

  for (const ve::MkfMode mode : {ve::MkfMode::kBaseline, ve::MkfMode::kReference}) {
    velest::eval::RunOptions opt;
    opt.log_path = log;
    opt.t0_unix_s = velest::eval::read_truth_t0(truth);
    ASSERT_TRUE(opt.t0_unix_s.has_value());
    EXPECT_DOUBLE_EQ(*opt.t0_unix_s, kT0);
    opt.mkf.mode = mode;
    opt.mkf.model = ve::MkfModel::kPaper;  // the synthetic drive has no tyre forces
    opt.car.gear_ratio = kGear;
    const std::string est =
        dir + (mode == ve::MkfMode::kBaseline ? "/synthetic.baseline.csv" : "/synthetic.reference.csv");
    std::FILE* f = std::fopen(est.c_str(), "w");
    ASSERT_NE(f, nullptr);
    velest::eval::RunSummary s;
    EXPECT_EQ(velest::eval::run_drive(opt, f, s), "");
    std::fclose(f);
    EXPECT_EQ(s.decode_errors, 0U);
    EXPECT_EQ(s.malformed_lines, 0U);
    EXPECT_EQ(s.inputs, d.events.size());

    std::string header;
    const auto rows = read_csv(est, &header);
    EXPECT_EQ(header, velest::eval::csv_header());
    ASSERT_EQ(rows.size(), d.truth.size());

    ve::MkfConfig mc;
    mc.mode = mode;
    mc.model = ve::MkfModel::kPaper;
    ve::MixedKalmanFilter direct(mc, ve::VehicleGeometry{});
    const std::vector<ve::MkfEstimate> e = vt::run_filter(d, direct);
    double ss_vx = 0, ss_vy = 0, ss_ay = 0;
    for (std::size_t k = 0; k < rows.size(); ++k) {
      EXPECT_NEAR(rows[k][0], static_cast<double>(d.truth[k].t_ns) * 1e-9, 1e-9);
      ss_vx += std::pow(rows[k][1] - e[k].vx_m_s, 2);
      ss_vy += std::pow(rows[k][2] - e[k].vy_m_s, 2);
      ss_ay += std::pow(rows[k][5] - e[k].ay_m_s2, 2);
    }
    const auto n = static_cast<double>(rows.size());
    // Only the CAN quantisation (and float signals) separates the two runs.
    EXPECT_LT(std::sqrt(ss_vx / n), 0.02) << static_cast<int>(mode);
    EXPECT_LT(std::sqrt(ss_vy / n), 0.02) << static_cast<int>(mode);
    EXPECT_LT(std::sqrt(ss_ay / n), 0.05) << static_cast<int>(mode);
    EXPECT_EQ(rows.back()[31], static_cast<double>(ve::SensorHealth::kFrozen));  // imu2_health
  }
}
