// The standard dataset: Table I composition, surface shares, scenarios, and
// byte-identical files for the same seed.
#include "velest/sim/dataset.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>

#include "test_paths.hpp"

namespace velest::sim {
namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

class Dataset : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_a_ = fs::path{velest::test::temp_path("dataset_test_a")};
    dir_b_ = fs::path{velest::test::temp_path("dataset_test_b")};
    fs::remove_all(dir_a_);
    fs::remove_all(dir_b_);
    rows_ = generate_dataset(dir_a_.string(), 7, write_drive_files, false);
    (void)generate_dataset(dir_b_.string(), 7, write_drive_files, false);
  }
  static void TearDownTestSuite() {
    fs::remove_all(dir_a_);
    fs::remove_all(dir_b_);
  }
  static fs::path dir_a_, dir_b_;
  static std::vector<ManifestRow> rows_;
};
fs::path Dataset::dir_a_;
fs::path Dataset::dir_b_;
std::vector<ManifestRow> Dataset::rows_;

TEST_F(Dataset, SplitsMirrorTableOne) {
  std::map<std::string, double> dur;
  std::map<std::string, int> n;
  for (const auto& r : rows_) {
    dur[r.split] += r.duration_s;
    ++n[r.split];
  }
  EXPECT_EQ(n["train"], 11);
  EXPECT_EQ(n["test"], 3);
  EXPECT_EQ(n["validation"], 4);
  EXPECT_NEAR(dur["train"], 1348.440, 1.0);
  EXPECT_NEAR(dur["test"], 308.485, 1.0);
  EXPECT_NEAR(dur["validation"], 280.990, 1.0);
}

TEST_F(Dataset, SurfaceSharesAndTemperatures) {
  std::map<std::string, double> dur;
  double total = 0.0;
  for (const auto& r : rows_) {
    dur[r.surface] += r.duration_s;
    total += r.duration_s;
    EXPECT_GE(r.ambient_C, 20.0);
    EXPECT_LE(r.ambient_C, 60.0);
  }
  EXPECT_NEAR(dur["flat"] / total, 0.35, 0.015);
  EXPECT_NEAR(dur["gravel"] / total, 0.29, 0.015);
  EXPECT_NEAR(dur["bumpy"] / total, 0.27, 0.015);
  EXPECT_NEAR(dur["wet"] / total, 0.09, 0.015);
}

TEST_F(Dataset, ScenariosArePresent) {
  bool launch = false;
  bool skidpad = false;
  bool freeze_in_test = false;
  double max_slip_deg = 0.0;
  for (const auto& r : rows_) {
    launch = launch || r.track == "acceleration";
    skidpad = skidpad || r.track == "skidpad";
    freeze_in_test = freeze_in_test || (r.split == "test" && r.faults.find("freeze:imu2") != std::string::npos);
    max_slip_deg = std::max(max_slip_deg, r.peak_beta_rear_deg);
  }
  EXPECT_TRUE(launch);
  EXPECT_TRUE(skidpad);
  EXPECT_TRUE(freeze_in_test);
  // The high-slip drives (aggression 1.15) of seed 7 peak at 6.9-7.75 deg of rear sideslip (the stability
  // limit is 5.6 deg at 1.15, transients go past it); 8.08 deg before the driver's trail braking and exit
  // power (6.9-8.1), so the former bound of 8.0 deg held by 1 %. Seed 1: 10.4 deg before, 9.9 after.
  EXPECT_GT(max_slip_deg, 7.5);
}

// The faults the app handles are in the training split (issue 15), so that
// the network is trained on what it gets then: an inverter silent at the front
// and at the rear (wheel speed and torque: the app's axle-partner substitute),
// the steering angle silent, an IMU frozen, a burst of frame loss on the whole
// bus (beside the rare frame loss of every drive).
TEST_F(Dataset, TheTrainingSplitHasTheFaultsTheAppHandles) {
  std::string train;
  for (const auto& r : rows_) {
    if (r.split == "train") {
      train += r.faults + ";";
    }
  }
  for (const char* f : {"dropout:inverter_f", "dropout:inverter_r", "dropout:steering", "freeze:imu",
                        "checksum_burst:imu", "frame_loss:all@0.000-end"}) {
    EXPECT_NE(train.find(f), std::string::npos) << f << " in " << train;
  }
  std::size_t bursts = 0;  // frame loss in a window, not the whole drive
  for (std::size_t at = train.find("frame_loss:all@"); at != std::string::npos;
       at = train.find("frame_loss:all@", at + 1)) {
    bursts += train.compare(at, 24, "frame_loss:all@0.000-end") != 0 ? 1U : 0U;
  }
  EXPECT_GE(bursts, 1U) << train;
}

TEST_F(Dataset, SameSeedByteIdenticalFiles) {
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir_a_)) {
    const fs::path other = dir_b_ / e.path().filename();
    ASSERT_TRUE(fs::exists(other)) << other;
    ASSERT_EQ(slurp(e.path()), slurp(other)) << e.path().filename();
    ++files;
  }
  EXPECT_GE(files, 18U * 2U + 1U);
}

TEST(DatasetPlan, DifferentSeedsDifferentDrives) {
  const auto a = standard_plan(1);
  const auto b = standard_plan(2);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_NE(a[2].spec.track_seed, b[2].spec.track_seed);
  EXPECT_EQ(a[2].spec.name, b[2].spec.name);
}

TEST(DatasetPlan, FsRulesLayoutsTakeEverySecondAutocrossDriveAndNothingElse) {
  const auto plain = standard_plan(5);
  const auto mixed = standard_plan(5, {.fs_rules_layouts = true});
  ASSERT_EQ(plain.size(), mixed.size());
  std::size_t autocross = 0;
  std::size_t fs_rules = 0;
  for (std::size_t i = 0; i < plain.size(); ++i) {
    const DriveSpec& p = plain[i].spec;
    const DriveSpec& m = mixed[i].spec;
    EXPECT_EQ(p.name, m.name);
    EXPECT_EQ(p.seed, m.seed);
    EXPECT_EQ(p.track_seed, m.track_seed);
    EXPECT_EQ(p.surface, m.surface);
    EXPECT_EQ(p.aggression, m.aggression);
    if (p.track != TrackKind::kAutocross) {
      EXPECT_EQ(m.track, p.track) << p.name;  // skidpad and acceleration stay
      continue;
    }
    if (autocross++ % 2 == 1) {
      EXPECT_EQ(m.track, TrackKind::kFsRules) << p.name;
      EXPECT_GE(m.track_length_m, 300.0);
      EXPECT_LE(m.track_length_m, 420.0);
      ++fs_rules;
    } else {
      EXPECT_EQ(m.track, TrackKind::kAutocross) << p.name;
      EXPECT_EQ(m.track_length_m, p.track_length_m);
    }
  }
  EXPECT_EQ(autocross, 14U);
  EXPECT_EQ(fs_rules, 7U);
  // the options combine: a randomised car on a rules layout
  const auto both = standard_plan(5, {.randomise = true, .fs_rules_layouts = true});
  EXPECT_EQ(both[3].spec.track, TrackKind::kFsRules);
  EXPECT_TRUE(both[3].spec.variation.has_value());
}

}  // namespace
}  // namespace velest::sim
