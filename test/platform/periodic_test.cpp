// Periodic timer and loop on simulated time: exact deadlines over a million
// periods, late ticks and the catch-up policy, and the loop on the real clock
// (allocation-free, operator new and malloc counted).
#include "velest/platform/periodic.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "velest/platform/alloc_counter.hpp"
#include "velest/platform/clock.hpp"
#include "velest/platform/loop.hpp"
#include "velest/platform/signals.hpp"
#include "velest/platform/telemetry.hpp"

namespace vp = velest::platform;

TEST(Period, OffsetsAreExactRationals) {
  const vp::Period p = vp::Period::from_hz(3);  // 333'333'333.33 ns
  ASSERT_TRUE(p.valid());
  EXPECT_EQ(p.offset_ns(0), 0);
  EXPECT_EQ(p.offset_ns(1), 333'333'333);
  EXPECT_EQ(p.offset_ns(2), 666'666'666);
  EXPECT_EQ(p.offset_ns(3), 1'000'000'000);
  EXPECT_EQ(p.offset_ns(3'000'000), INT64_C(1'000'000'000'000'000));
  EXPECT_EQ(vp::Period::from_hz(200).offset_ns(200), 1'000'000'000);
  EXPECT_EQ(vp::Period::from_ns(5'000'000).offset_ns(7), 35'000'000);
}

TEST(Period, IndexAtOrBeforeInvertsOffset) {
  for (const vp::Period p : {vp::Period::from_hz(3), vp::Period::from_hz(200), vp::Period::from_hz(7),
                             vp::Period::from_ns(5'000'000), vp::Period::from_ns(1)}) {
    for (std::int64_t k = 0; k < 2000; k += 7) {
      const std::int64_t t = p.offset_ns(k);
      EXPECT_EQ(p.index_at_or_before(t), k);
      if (p.offset_ns(k + 1) - t > 1) {
        EXPECT_EQ(p.index_at_or_before(t + 1), k);
      }
      EXPECT_EQ(p.index_at_or_before(p.offset_ns(k + 1) - 1), k);
    }
  }
}

TEST(Period, Validity) {
  EXPECT_TRUE(vp::Period::from_hz(200).valid());
  EXPECT_FALSE(vp::Period::from_hz(0).valid());
  EXPECT_FALSE(vp::Period::from_hz(-5).valid());
  EXPECT_FALSE(vp::Period::from_ns(0).valid());
  EXPECT_FALSE((vp::Period{1'000'000'000, 2'000'000'000}).valid());
}

TEST(SimulatedClock, SleepJumpsToDeadlinePlusLatency) {
  vp::SimulatedClock c{100};
  EXPECT_EQ(c.now_ns(), 100);
  EXPECT_EQ(c.sleep_until_ns(1000), vp::SleepStatus::kWoke);
  EXPECT_EQ(c.now_ns(), 1000);
  c.advance_ns(50);
  c.advance_ns(-10);  // ignored
  EXPECT_EQ(c.now_ns(), 1050);
  c.sleep_until_ns(10);  // in the past: time does not go back
  EXPECT_EQ(c.now_ns(), 1050);
  c.set_wake_latency(7, 0);
  c.sleep_until_ns(2000);
  EXPECT_EQ(c.now_ns(), 2007);
}

TEST(SimulatedClock, JitterIsDeterministicAndBounded) {
  vp::SimulatedClock a;
  vp::SimulatedClock b;
  a.set_wake_latency(1000, 500, 42);
  b.set_wake_latency(1000, 500, 42);
  std::int64_t t = 0;
  bool varied = false;
  std::int64_t first = -1;
  for (int i = 0; i < 1000; ++i) {
    t += 1'000'000;
    a.sleep_until_ns(t);
    b.sleep_until_ns(t);
    ASSERT_EQ(a.now_ns(), b.now_ns());
    const std::int64_t lat = a.now_ns() - t;
    ASSERT_GE(lat, 1000);
    ASSERT_LE(lat, 1500);
    if (first < 0) {
      first = lat;
    } else if (lat != first) {
      varied = true;
    }
  }
  EXPECT_TRUE(varied);
}

// A million 200 Hz periods with jittery wake-ups and varying compute time
// shorter than the period: every deadline is exactly epoch + k * 5 ms, no tick
// is late, none skipped, and the loop allocates nothing.
TEST(PeriodicTimer, NoDriftOverAMillionPeriods) {
  ASSERT_TRUE(vp::alloc_counter_linked());
  vp::SimulatedClock clock{123'456'789};
  clock.set_wake_latency(2'000, 60'000, 7);
  vp::PeriodicTimer timer{clock, vp::PeriodicConfig{}};
  vp::TimingTelemetry telemetry{timer.config().period.nominal_ns()};
  vp::StopFlag stop;
  timer.start_at(1'000'000'000);
  constexpr std::uint64_t kN = 1'000'000;
  std::uint64_t expected = 0;
  bool exact = true;
  std::uint64_t work = 1;
  const vp::AllocationCounter allocations;
  const vp::LoopExit exit = vp::run_periodic(
      timer, stop, telemetry,
      [&](const vp::Tick& t) noexcept {
        exact = exact && t.index == expected &&
                t.deadline_ns == 1'000'000'000 + static_cast<std::int64_t>(t.index) * 5'000'000 && !t.late &&
                t.skipped == 0;
        ++expected;
        work = work * 6364136223846793005ULL + 1442695040888963407ULL;
        clock.advance_ns(static_cast<std::int64_t>(100'000 + (work >> 33) % 3'000'000));  // 0.1-3.1 ms
        return true;
      },
      kN);
  EXPECT_EQ(allocations.count(), 0u);
  EXPECT_EQ(exit, vp::LoopExit::kCycleLimit);
  EXPECT_TRUE(exact);
  EXPECT_EQ(expected, kN);
  EXPECT_EQ(timer.counters().ticks, kN);
  EXPECT_EQ(timer.counters().late_ticks, 0u);
  EXPECT_EQ(timer.counters().skipped_periods, 0u);
  EXPECT_EQ(timer.next_index(), kN);
  EXPECT_EQ(timer.deadline_ns(kN), 1'000'000'000 + INT64_C(5'000'000'000'000));  // exactly 5000 s later
  // The clock is in the last period, behind the last deadline by at most one period.
  EXPECT_GE(clock.now_ns(), timer.deadline_ns(kN - 1));
  EXPECT_LT(clock.now_ns(), timer.deadline_ns(kN));
  vp::TimingSnapshot s;
  ASSERT_TRUE(telemetry.snapshot(s));
  EXPECT_EQ(s.cycles, kN);
  EXPECT_EQ(s.wake_latency.count(), kN);
  EXPECT_GE(s.wake_latency.min(), 2'000);
  EXPECT_LE(s.wake_latency.max(), 62'000);
  EXPECT_GE(s.compute.min(), 100'000);
  EXPECT_LT(s.compute.max(), 3'100'000);
}

// A rate that is not a whole number of nanoseconds stays exact: at 3 Hz,
// 300'000 periods end at exactly 100'000 s, and a million at 1e6 / 3 s
// (rounded down to the nanosecond, not accumulated).
TEST(PeriodicTimer, NonIntegerPeriodDoesNotDrift) {
  vp::SimulatedClock clock;
  vp::PeriodicTimer timer{clock, vp::PeriodicConfig{vp::Period::from_hz(3), 0}};
  timer.start_at(0);
  vp::Tick t;
  for (int i = 0; i < 300'000; ++i) {
    ASSERT_EQ(timer.wait(t), vp::WaitStatus::kTick);
  }
  EXPECT_EQ(t.index, 299'999u);
  EXPECT_EQ(t.deadline_ns, INT64_C(99'999'666'666'666));  // 299'999 / 3 s, rounded down
  EXPECT_EQ(timer.deadline_ns(300'000), INT64_C(100'000'000'000'000));
  EXPECT_EQ(timer.deadline_ns(1'000'000), INT64_C(333'333'333'333'333));
}

// Overruns with the default policy (skip to the latest passed deadline).
TEST(PeriodicTimer, OverrunsSkipToLatestDeadline) {
  vp::SimulatedClock clock;
  vp::PeriodicTimer timer{clock, vp::PeriodicConfig{vp::Period::from_ns(1000), 0}};
  timer.start_at(1000);
  vp::Tick t;
  ASSERT_EQ(timer.wait(t), vp::WaitStatus::kTick);  // index 0 at 1000, on time
  EXPECT_FALSE(t.late);
  EXPECT_EQ(t.index, 0u);
  clock.advance_ns(1500);  // compute 1.5 periods: now 2500, deadline 1 (2000) passed
  ASSERT_EQ(timer.wait(t), vp::WaitStatus::kTick);
  EXPECT_TRUE(t.late);
  EXPECT_EQ(t.index, 1u);
  EXPECT_EQ(t.skipped, 0u);
  EXPECT_EQ(t.latency_ns, 500);
  clock.advance_ns(3200);  // now 5700: deadlines 2 (3000), 3 (4000) and 4 (5000) passed
  ASSERT_EQ(timer.wait(t), vp::WaitStatus::kTick);
  EXPECT_TRUE(t.late);
  EXPECT_EQ(t.index, 4u);
  EXPECT_EQ(t.skipped, 2u);
  EXPECT_EQ(t.deadline_ns, 5000);
  EXPECT_EQ(t.latency_ns, 700);
  ASSERT_EQ(timer.wait(t), vp::WaitStatus::kTick);  // back on the grid: sleeps to 6000
  EXPECT_FALSE(t.late);
  EXPECT_EQ(t.index, 5u);
  EXPECT_EQ(t.wake_ns, 6000);
  EXPECT_EQ(timer.counters().ticks, 4u);
  EXPECT_EQ(timer.counters().late_ticks, 2u);
  EXPECT_EQ(timer.counters().skipped_periods, 2u);
}

TEST(PeriodicTimer, CatchUpRunsMissedTicksThenSkips) {
  vp::SimulatedClock clock;
  vp::PeriodicTimer timer{clock, vp::PeriodicConfig{vp::Period::from_ns(1000), 2}};
  timer.start_at(0);
  vp::Tick t;
  ASSERT_EQ(timer.wait(t), vp::WaitStatus::kTick);  // index 0
  clock.advance_ns(5500);                           // deadlines 1..5 passed
  std::vector<std::uint64_t> indices;
  std::vector<std::uint32_t> skipped;
  for (int i = 0; i < 4; ++i) {
    ASSERT_EQ(timer.wait(t), vp::WaitStatus::kTick);
    indices.push_back(t.index);
    skipped.push_back(t.skipped);
  }
  // Behind by 4 after deadline 1: two may be caught up, so 1..2 are skipped,
  // 3, 4, 5 run back to back, then 6 is waited for.
  EXPECT_EQ(indices, (std::vector<std::uint64_t>{3, 4, 5, 6}));
  EXPECT_EQ(skipped, (std::vector<std::uint32_t>{2, 0, 0, 0}));
  EXPECT_EQ(timer.counters().late_ticks, 3u);
  EXPECT_EQ(timer.counters().skipped_periods, 2u);
  EXPECT_EQ(t.wake_ns, 6000);
}

// The loop records late ticks and skipped periods in the telemetry, and
// stops on request from the body and from the stop flag.
TEST(RunPeriodic, TelemetryCountsOverrunsAndStops) {
  vp::SimulatedClock clock;
  vp::PeriodicTimer timer{clock, vp::PeriodicConfig{vp::Period::from_hz(200), 0}};
  vp::TimingTelemetry telemetry{5'000'000};
  vp::StopFlag stop;
  timer.start_at(0);
  const vp::LoopExit exit = vp::run_periodic(timer, stop, telemetry, [&](const vp::Tick& t) noexcept {
    // Every 100th cycle takes 12.5 ms: two deadlines pass, the tick after it is late.
    clock.advance_ns(t.index % 100 == 50 ? 12'500'000 : 1'000'000);
    return t.index < 999;
  });
  EXPECT_EQ(exit, vp::LoopExit::kBodyStopped);
  vp::TimingSnapshot s;
  ASSERT_TRUE(telemetry.snapshot(s));
  // Cycles 50, 150, ... (10 of them below 999) overrun by 7.5 ms: the next
  // tick is late by 2.5 ms (its deadline +5 ms passed, +10 ms passed too: one skipped).
  EXPECT_EQ(s.late_ticks, 10u);
  EXPECT_EQ(s.skipped_periods, 10u);
  EXPECT_EQ(s.worst_late_ns, 2'500'000);
  EXPECT_EQ(s.worst_compute_ns, 12'500'000);
  EXPECT_EQ(s.worst_compute_cycle, 50u);
  EXPECT_EQ(s.cycles + s.skipped_periods, 1000u);
  EXPECT_EQ(s.wake_latency.count() + s.late_ticks, s.cycles);

  stop.request_stop();
  const vp::LoopExit second = vp::run_periodic(timer, stop, telemetry, [](const vp::Tick&) noexcept { return true; });
  EXPECT_EQ(second, vp::LoopExit::kStopRequested);
}

// The same loop on CLOCK_MONOTONIC: 20 ticks at 1 kHz, in order, deadlines
// on the grid. No timing asserts (shared machines are noisy).
TEST(RunPeriodic, RunsOnTheMonotonicClock) {
  vp::MonotonicClock clock;
  vp::PeriodicTimer timer{clock, vp::PeriodicConfig{vp::Period::from_hz(1000), 0}};
  vp::TimingTelemetry telemetry{1'000'000};
  vp::StopFlag stop;
  timer.start();
  const std::int64_t epoch = timer.deadline_ns(0);
  std::uint64_t n = 0;
  bool ordered = true;
  std::uint64_t last = 0;
  ASSERT_TRUE(vp::alloc_counter_linked());
  const vp::AllocationCounter allocations;  // clock_nanosleep and clock_gettime included
  const vp::LoopExit exit = vp::run_periodic(
      timer, stop, telemetry,
      [&](const vp::Tick& t) noexcept {
        ordered = ordered && (n == 0 || t.index > last) && t.wake_ns >= t.deadline_ns &&
                  t.deadline_ns == epoch + static_cast<std::int64_t>(t.index) * 1'000'000;
        last = t.index;
        ++n;
        return true;
      },
      20);
  EXPECT_EQ(allocations.count(), 0u);
  EXPECT_EQ(exit, vp::LoopExit::kCycleLimit);
  EXPECT_EQ(n, 20u);
  EXPECT_TRUE(ordered);
  vp::TimingSnapshot s;
  ASSERT_TRUE(telemetry.snapshot(s));
  EXPECT_EQ(s.cycles, 20u);
  EXPECT_EQ(s.cycles + s.skipped_periods, last + 1);
}
