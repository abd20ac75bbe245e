#include "velest/sim/track.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "test_paths.hpp"

namespace velest::sim {
namespace {

std::string tmp(const char* name) { return velest::test::temp_path(name); }

TEST(Track, SkidpadRadiusAndLength) {
  const Track t = make_skidpad();
  EXPECT_FALSE(t.closed());
  // four laps of 2 pi 9.125 m plus entry and exit
  EXPECT_NEAR(t.length_m(), 4 * 2 * 3.141592653589793 * 9.125 + 15.0 + 25.0, 2.0);
  const std::size_t mid = t.index_at(15.0 + 2 * 3.141592653589793 * 9.125);
  EXPECT_NEAR(std::abs(t.curvature(mid)), 1.0 / 9.125, 0.01);
  EXPECT_LT(t.curvature(mid), 0.0);  // right circle first (clockwise)
}

TEST(Track, AutocrossIsClosedFormulaStudentLike) {
  for (std::uint64_t seed : {1U, 2U, 3U, 4U, 5U, 6U}) {
    const Track t = make_autocross(seed, 450.0);
    EXPECT_TRUE(t.closed());
    EXPECT_GT(t.length_m(), 300.0);
    EXPECT_LT(t.length_m(), 700.0);
    EXPECT_GE(1.0 / t.max_abs_curvature(), 4.4) << seed;  // hairpins >= 9 m outside diameter
    EXPECT_GE(t.w_left(0) + t.w_right(0), 3.0);
    // closed: the last sample is next to the first
    const std::size_t n = t.size();
    EXPECT_LT(std::hypot(t.x(n - 1) - t.x(0), t.y(n - 1) - t.y(0)), 1.0);
  }
  // deterministic, and seeds differ
  const Track a = make_autocross(9, 400.0);
  const Track b = make_autocross(9, 400.0);
  const Track c = make_autocross(10, 400.0);
  EXPECT_EQ(a.size(), b.size());
  EXPECT_EQ(a.x(100), b.x(100));
  EXPECT_NE(a.length_m(), c.length_m());
}

TEST(Track, CsvRoundTrip) {
  const Track t = make_autocross(3, 400.0);
  const std::string path = tmp("velest_sim_track_test.csv");
  t.write_csv(path);
  const Track u = load_track_csv(path);
  EXPECT_TRUE(u.closed());
  EXPECT_NEAR(u.length_m(), t.length_m(), 1.0);
  std::filesystem::remove(path);
}

TEST(Track, CsvWithTwoColumnsAndHeader) {
  const std::string path = tmp("velest_sim_track_2col.csv");
  {
    std::ofstream f(path);
    f << "# my layout\nx,y\n";
    for (int i = 0; i <= 100; ++i) {
      f << i << ",0\n";
    }
  }
  const Track t = load_track_csv(path);
  EXPECT_FALSE(t.closed());
  EXPECT_NEAR(t.length_m(), 100.0, 1e-6);
  EXPECT_DOUBLE_EQ(t.w_left(10), 1.5);
  std::filesystem::remove(path);
}

TEST(Track, BadCsvReportsTheLine) {
  const std::string path = tmp("velest_sim_track_bad.csv");
  {
    std::ofstream f(path);
    f << "x_m,y_m,w_left_m,w_right_m\n0,0,1,1\n1,0,1,1\n2,zero,1,1\n";
  }
  try {
    (void)load_track_csv(path);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(":4:"), std::string::npos) << e.what();
  }
  {
    std::ofstream f(path);
    f << "0,0\n1,0,3\n";
  }
  EXPECT_THROW((void)load_track_csv(path), std::runtime_error);
  EXPECT_THROW((void)load_track_csv(tmp("velest_sim_no_such_file.csv")), std::runtime_error);
  std::filesystem::remove(path);
}

// A centreline point 2e30 m away (found by fuzzing): a clear error, not a
// std::length_error from sampling the track every 0.25 m.
TEST(Track, AFarOffPointIsAnErrorNotAHugeAllocation) {
  const std::string path = tmp("velest_sim_track_far.csv");
  {
    std::ofstream f(path);
    f << "0,0\n10,0\n20,5\n2000000000000000000000000000000,0\n";
  }
  try {
    (void)load_track_csv(path);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("more than the 100 km a track may be"), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace velest::sim
