// The committed sample drive (test/data/sim/sample.*) is what the simulator
// produces today: any change of the model shows up here and the sample must be
// regenerated (see tools/sim/README.md). Compared with tolerances, so that the
// last-bit differences of another C library or architecture do not fail it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "test_paths.hpp"
#include "velest/sim/drive.hpp"

namespace velest::sim {
namespace {

std::string data_dir() { return velest::test::source_path("test/data/sim"); }

/// The spec of `velest-sim drive --out test/data/sim/sample --track autocross --track-seed 3
/// --length 350 --duration 25 --aggression 1.1 --seed 42 --fault freeze:imu2@18`.
DriveSpec sample_spec() {
  DriveSpec d;
  d.name = "sample";
  d.track = TrackKind::kAutocross;
  d.track_seed = 3;
  d.track_length_m = 350.0;
  d.duration_s = 25.0;
  d.aggression = 1.1;
  d.seed = 42;
  d.faults.push_back({FaultKind::kFreeze, static_cast<int>(Stream::kImu2), 18.0, 1e9, 1.0});
  return d;
}

std::vector<std::vector<double>> read_numeric_rows(const std::string& path, std::size_t columns) {
  std::ifstream f(path);
  std::vector<std::vector<double>> rows;
  std::string line;
  bool header = false;
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#') {
      continue;
    }
    if (!header) {
      header = true;
      continue;
    }
    std::stringstream ss(line);
    std::string cell;
    std::vector<double> v;
    while (v.size() < columns && std::getline(ss, cell, ',')) {
      v.push_back(std::stod(cell));
    }
    rows.push_back(v);
  }
  return rows;
}

TEST(Sample, CommittedSampleMatchesTheSimulator) {
  const std::string truth = data_dir() + "/sample.truth.csv";
  const auto committed = read_numeric_rows(truth, 15);  // t_s .. psi_rad
  ASSERT_FALSE(committed.empty()) << "missing " << truth;
  const DriveResult r = run_drive(sample_spec());
  ASSERT_EQ(committed.size(), r.truth.size());
  double max_dv = 0.0;
  for (std::size_t i = 0; i < r.truth.size(); ++i) {
    const TruthRow& w = r.truth[i];
    const auto& c = committed[i];
    ASSERT_NEAR(c[0], w.t_s, 1e-9);
    max_dv = std::max({max_dv, std::abs(c[1] - w.vx), std::abs(c[2] - w.vy), std::abs(c[3] - w.r)});
  }
  EXPECT_LT(max_dv, 1e-3) << "the model changed: regenerate test/data/sim/sample.* (tools/sim/README.md)";
  // the log has one line per frame
  std::ifstream log(data_dir() + "/sample.log");
  std::size_t lines = 0;
  std::string line;
  while (std::getline(log, line)) {
    ++lines;
  }
  EXPECT_NEAR(static_cast<double>(lines), static_cast<double>(r.events.size()), 2.0);
}

}  // namespace
}  // namespace velest::sim
