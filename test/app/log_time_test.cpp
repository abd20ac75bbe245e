// Log time: gaps and jumps back in the input's time move the grid (keeping
// its phase) instead of being integrated through; wall-clock steps in
// `velest run` move the grid by whole periods.
#include "velest/app/log_time.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace {

namespace app = velest::app;
using velest::estimation::TimeNs;

constexpr TimeNs kMs = 1'000'000;
constexpr TimeNs kS = 1'000 * kMs;
constexpr TimeNs kP = 5 * kMs;

TEST(LogTime, GridShiftLandsOnTheFirstInstantAtOrAfterTheStamp) {
  EXPECT_EQ(app::grid_shift_to(100 * kMs, 100 * kMs, kP), 0);
  EXPECT_EQ(app::grid_shift_to(100 * kMs, 101 * kMs, kP), 5 * kMs);
  EXPECT_EQ(100 * kMs + app::grid_shift_to(100 * kMs, 3600 * kS + 1, kP), 3600 * kS + kP);
  EXPECT_EQ(app::grid_shift_to(100 * kMs, 52 * kMs, kP), -45 * kMs);  // back: the instant at or after 52 ms is 55 ms
  EXPECT_EQ(app::grid_shift_to(100 * kMs, 50 * kMs, kP), -50 * kMs);
  // a grid not on multiples of the period (--t0 anywhere) keeps its phase
  EXPECT_EQ((103 * kMs + app::grid_shift_to(103 * kMs, 200 * kMs, kP)) % kP, 3 * kMs);
  // the year 2100 from 2026: no overflow
  const TimeNs t2026 = 1'780'308'000 * kS;
  const TimeNs t2100 = 4'102'444'800 * kS;
  EXPECT_EQ(t2026 + app::grid_shift_to(t2026, t2100, kP), t2100);
}

TEST(LogTime, GapsAndJumpsBackBeyondTheLimitAreCountedWithTheFirst) {
  app::LogTimeGuard g{2 * kS, kP};
  EXPECT_EQ(g.check(10 * kS, 10 * kS + 3 * kMs, 1), 0);
  EXPECT_EQ(g.check(10 * kS, 12 * kS, 2), 0);  // exactly the limit: integrated through
  EXPECT_EQ(g.check(10 * kS, 10 * kS - 2 * kS, 3), 0);
  EXPECT_EQ(g.gaps() + g.jumps_back(), 0U);
  EXPECT_EQ(g.check(10 * kS, 10 * kS + 3600 * kS + 2 * kMs, 40), 3600 * kS + kP);
  EXPECT_EQ(g.check(3610 * kS, 100 * kS, 41), -3510 * kS);
  EXPECT_EQ(g.gaps(), 1U);
  EXPECT_EQ(g.jumps_back(), 1U);
  EXPECT_EQ(g.first_line(), 40U);
  EXPECT_EQ(g.first_delta_ns(), 3600 * kS + 2 * kMs);
}

TEST(LogTime, NoLimitNeverJumps) {
  app::LogTimeGuard g{0, kP};
  EXPECT_EQ(g.check(0, 1'000'000 * kS, 1), 0);
  EXPECT_EQ(g.gaps(), 0U);
}

TEST(LogTime, ClockStepsMoveTheOffsetByWholePeriodsAndJitterDoesNot) {
  const TimeNs off = 1'780'000'000 * kS;
  EXPECT_EQ(app::clock_step_shift(off, off + 40'000, kP), 0);  // 40 us: jitter
  EXPECT_EQ(app::clock_step_shift(off, off - kP + 1, kP), 0);
  EXPECT_EQ(app::clock_step_shift(off, off + 3600 * kS + 1 * kMs, kP), 3600 * kS);
  EXPECT_EQ(app::clock_step_shift(off, off - 3600 * kS - 3 * kMs, kP), -3600 * kS - kP);
  EXPECT_EQ(app::clock_step_shift(off, off + 7 * kMs, kP), kP);
}

// velest replay --cycles-at: one instant per line; anything else is an error
// naming the line (was: fscanf("%lf"), so "nan" or 1e300 went into llround()).
TEST(LogTime, InstantsAreParsedStrictlyAndSorted) {
  std::string error;
  const auto ok = app::parse_instants("# run capture\n1780308000.010000\n\n1780308000.005000\r\n", error);
  ASSERT_TRUE(ok) << error;
  EXPECT_EQ(*ok, (std::vector<TimeNs>{1'780'308'000'005'000'000, 1'780'308'000'010'000'000}));
  for (const char* bad : {"1.0\nnan\n", "1.0\n-5\n", "1e300\n", "1.0 x\n", "inf\n", "99999999999\n"}) {
    EXPECT_FALSE(app::parse_instants(bad, error)) << bad;
  }
  EXPECT_FALSE(app::parse_instants("1.0\n2.0\nnan\n", error));
  EXPECT_EQ(error.rfind("line 3: \"nan\" is not a time", 0), 0U) << error;
  EXPECT_FALSE(app::read_instants("/nonexistent/cycles.txt", error));
  EXPECT_NE(error.find("cannot open"), std::string::npos) << error;
}

}  // namespace
