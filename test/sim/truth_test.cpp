#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "test_paths.hpp"
#include "velest/sim/drive.hpp"

namespace velest::sim {
namespace {

TEST(Truth, FileFormatIsStable) {
  DriveSpec d;
  d.name = "truth_test";
  d.track = TrackKind::kAutocross;
  d.track_seed = 4;
  d.surface = SurfaceKind::kGravel;
  d.duration_s = 12.0;
  d.seed = 3;
  d.faults.push_back({FaultKind::kFreeze, static_cast<int>(Stream::kImu2), 8.0, 1e9, 1.0});
  const DriveResult r = run_drive(d);
  const std::string path = velest::test::temp_path("truth_test.truth.csv");
  write_truth_csv(r, path);
  std::ifstream f(path);
  std::string line;
  std::vector<std::string> comments;
  std::string header;
  std::vector<std::string> rows;
  while (std::getline(f, line)) {
    if (line.rfind("#", 0) == 0) {
      comments.push_back(line);
    } else if (header.empty()) {
      header = line;
    } else {
      rows.push_back(line);
    }
  }
  ASSERT_GE(comments.size(), 8U);
  EXPECT_EQ(comments[0], "# velest-sim truth v1");
  EXPECT_EQ(comments[2], "# seed: 3");
  EXPECT_EQ(comments[4], "# surface: gravel");
  EXPECT_NE(std::find(comments.begin(), comments.end(), "# t0_unix_s: 1780308000.000000"), comments.end());
  EXPECT_NE(std::find(comments.begin(), comments.end(), "# reserved: false"), comments.end()) << "seeds 3 and 4";
  EXPECT_EQ(header.rfind("t_s,vx_m_s,vy_m_s,yaw_rate_rad_s,ax_m_s2,ay_m_s2,beta_rad,beta_rear_rad,slip_fl,slip_fr,"
                         "slip_rl,slip_rr,x_m,y_m,psi_rad,surface,event,",
                         0),
            0U);
  ASSERT_EQ(rows.size(), static_cast<std::size_t>(12.0 * 200.0) + 1);
  // 200 Hz grid from t = 0
  for (std::size_t i = 0; i < rows.size(); i += 250) {
    EXPECT_NEAR(std::stod(rows[i].substr(0, rows[i].find(','))), static_cast<double>(i) * 0.005, 1e-9);
  }
  EXPECT_NE(rows.front().find(",gravel,standstill,"), std::string::npos);
  EXPECT_NE(rows.back().find("freeze:imu2"), std::string::npos);
  std::filesystem::remove(path);
}

TEST(Truth, RowsAreConsistent) {
  DriveSpec d;
  d.track = TrackKind::kAutocross;
  d.duration_s = 20.0;
  const DriveResult r = run_drive(d);
  for (const TruthRow& w : r.truth) {
    const double v = std::hypot(w.vx, w.vy);
    if (v > 0.5) {
      ASSERT_NEAR(w.beta, std::atan2(w.vy, w.vx), 1e-12);
      ASSERT_NEAR(w.beta_rear, std::atan2(w.vy - kDefaultCar.lr_m() * w.r, w.vx), 1e-12);
    }
  }
  // the pose integrates the body velocity
  for (std::size_t i = 400; i + 1 < r.truth.size(); i += 200) {
    const TruthRow& a = r.truth[i];
    const TruthRow& b = r.truth[i + 1];
    const double vx_w = a.vx * std::cos(a.psi) - a.vy * std::sin(a.psi);
    EXPECT_NEAR((b.x - a.x) / 0.005, vx_w, 0.05 * std::max(1.0, std::abs(vx_w)) + 0.05);
  }
}

}  // namespace
}  // namespace velest::sim
