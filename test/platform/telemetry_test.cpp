// Histogram bins and percentiles, the telemetry summary and report, and the
// consistency of snapshots taken while the loop thread records.
#include "velest/platform/telemetry.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <thread>
#include <vector>

#include "velest/platform/alloc_counter.hpp"

namespace vp = velest::platform;
using vp::Histogram;

TEST(Histogram, BinsAreContiguousAndNarrow) {
  // Every bin starts where the previous one ended, and is at most 1/32 of its lower bound wide.
  for (std::size_t i = 1; i < Histogram::kBins; ++i) {
    ASSERT_EQ(Histogram::bin_lower(i), Histogram::bin_lower(i - 1) + Histogram::bin_width(i - 1)) << i;
    if (Histogram::bin_lower(i) >= Histogram::kSub) {
      ASSERT_LE(Histogram::bin_width(i) * Histogram::kSub, Histogram::bin_lower(i)) << i;
    }
  }
  // bin_of maps each bin's first and last values back to it.
  for (std::size_t i = 0; i < Histogram::kBins; ++i) {
    const std::int64_t lo = Histogram::bin_lower(i);
    ASSERT_EQ(Histogram::bin_of(lo), i);
    ASSERT_EQ(Histogram::bin_of(lo + Histogram::bin_width(i) - 1), i);
  }
  EXPECT_EQ(Histogram::bin_of(-5), 0u);
  EXPECT_EQ(Histogram::bin_of(31), 31u);
  EXPECT_EQ(Histogram::bin_of(INT64_C(1) << 40), Histogram::kBins - 1);
  EXPECT_EQ(Histogram::bin_of(INT64_MAX), Histogram::kBins - 1);
  EXPECT_EQ(Histogram::bin_lower(Histogram::kBins - 1) + Histogram::bin_width(Histogram::kBins - 1),
            INT64_C(1) << (Histogram::kMaxExponent + 1));
}

TEST(Histogram, PercentilesOfSmallValuesAreExact) {
  Histogram h;
  for (int v = 1; v <= 20; ++v) {  // 1..20 ns: 1 ns bins
    h.record(v);
  }
  EXPECT_EQ(h.count(), 20u);
  EXPECT_EQ(h.percentile(50.0), 10);  // nearest rank ceil(0.5 * 20) = 10th value
  EXPECT_EQ(h.percentile(95.0), 19);
  EXPECT_EQ(h.percentile(100.0), 20);
  EXPECT_EQ(h.percentile(0.0), 1);
  EXPECT_EQ(h.min(), 1);
  EXPECT_EQ(h.max(), 20);
  EXPECT_DOUBLE_EQ(h.mean(), 10.5);
}

// Against an exact nearest-rank percentile of the raw values: within half a
// bin width (1/64 relative) for a heavy-tailed latency-like distribution.
TEST(Histogram, PercentilesWithinHalfABinOfExact) {
  Histogram h;
  std::vector<std::int64_t> raw;
  std::uint64_t x = 88172645463325252ULL;
  for (int i = 0; i < 100'000; ++i) {
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    const double u = static_cast<double>(x >> 11) * 0x1.0p-53;
    // 38 us typical, long tail up to tens of ms (like a VM's wake-ups).
    const auto v = static_cast<std::int64_t>(30'000.0 + 8'000.0 / std::pow(1.0 - u * 0.9999, 1.5));
    raw.push_back(v);
    h.record(v);
  }
  std::sort(raw.begin(), raw.end());
  for (const double p : {1.0, 10.0, 50.0, 90.0, 99.0, 99.9, 99.99}) {
    const auto rank = static_cast<std::size_t>(std::ceil(p / 100.0 * static_cast<double>(raw.size())));
    const std::int64_t exact = raw[rank - 1];
    const std::int64_t got = h.percentile(p);
    EXPECT_NEAR(static_cast<double>(got), static_cast<double>(exact), static_cast<double>(exact) / 64.0 + 1.0) << p;
  }
  EXPECT_EQ(h.percentile(100.0), raw.back());
  EXPECT_EQ(h.max(), raw.back());
  EXPECT_EQ(h.min(), raw.front());
}

TEST(Histogram, EmptyAndOutOfRange) {
  Histogram h;
  EXPECT_EQ(h.percentile(50.0), 0);
  EXPECT_EQ(h.max(), 0);
  EXPECT_EQ(h.mean(), 0.0);
  h.record(-100);  // recorded as 0
  h.record(INT64_C(1) << 45);
  EXPECT_EQ(h.min(), 0);
  EXPECT_EQ(h.bin_count(0), 1u);
  EXPECT_EQ(h.bin_count(Histogram::kBins - 1), 1u);
  EXPECT_EQ(h.percentile(100.0), INT64_C(1) << 45);
  EXPECT_EQ(h.percentile(std::nan("")), 0);
}

TEST(Histogram, RecordAndPercentileDoNotAllocate) {
  ASSERT_TRUE(vp::alloc_counter_linked());
  Histogram h;
  const vp::AllocationCounter allocations;
  std::int64_t acc = 0;
  for (std::int64_t v = 0; v < 10'000; ++v) {
    h.record(v * 977);
    acc += h.percentile(99.0);
  }
  EXPECT_EQ(allocations.count(), 0u);
  EXPECT_GT(acc, 0);
}

vp::Tick tick(std::uint64_t index, std::int64_t latency_ns, bool late = false, std::uint32_t skipped = 0) {
  vp::Tick t;
  t.index = index;
  t.deadline_ns = static_cast<std::int64_t>(index) * 5'000'000;
  t.wake_ns = t.deadline_ns + latency_ns;
  t.latency_ns = latency_ns;
  t.late = late;
  t.skipped = skipped;
  return t;
}

TEST(TimingTelemetry, SummaryAndReport) {
  ASSERT_TRUE(vp::alloc_counter_linked());
  vp::TimingTelemetry tel{5'000'000};
  {
    const vp::AllocationCounter allocations;
    for (std::uint64_t i = 0; i < 1000; ++i) {
      // 40 us wake-up latency, 1 ms compute; cycle 500 wakes 2 ms late; cycle 700 starts late, after 3 skipped.
      const bool late = i == 700;
      tel.record(tick(i, i == 500 ? 2'000'000 : (late ? 1'500'000 : 40'000), late, late ? 3 : 0),
                 i == 900 ? 4'000'000 : 1'000'000);
    }
    const vp::TimingSummary live = tel.summary();
    EXPECT_EQ(live.cycles, 1000u);
    EXPECT_EQ(allocations.count(), 0u);
  }
  vp::TimingSnapshot s;
  ASSERT_TRUE(tel.snapshot(s));
  EXPECT_EQ(s.cycles, 1000u);
  EXPECT_EQ(s.wake_latency.count(), 999u);  // the late tick did not sleep
  EXPECT_EQ(s.late_ticks, 1u);
  EXPECT_EQ(s.skipped_periods, 3u);
  EXPECT_EQ(s.worst_late_ns, 1'500'000);
  EXPECT_EQ(s.worst_latency_ns, 2'000'000);
  EXPECT_EQ(s.worst_latency_cycle, 500u);
  EXPECT_EQ(s.worst_compute_ns, 4'000'000);
  EXPECT_EQ(s.worst_compute_cycle, 900u);

  const vp::TimingSummary sum = vp::summarize(s);
  EXPECT_EQ(sum.cycles, 1000u);
  EXPECT_EQ(sum.late_ticks, 1u);
  EXPECT_EQ(sum.skipped_periods, 3u);
  EXPECT_NEAR(sum.latency_p50_us, 40u, 1u);
  EXPECT_NEAR(sum.latency_p99_us, 40u, 1u);
  EXPECT_EQ(sum.latency_max_us, 2000u);
  EXPECT_NEAR(sum.compute_p50_us, 1000u, 16u);
  EXPECT_EQ(sum.compute_max_us, 4000u);

  const std::string report = vp::format_timing_report(s);
  EXPECT_NE(report.find("1000 cycles at 5.000 ms (200.0 Hz)"), std::string::npos) << report;
  EXPECT_NE(report.find("1 late"), std::string::npos) << report;
  EXPECT_NE(report.find("3 periods skipped"), std::string::npos) << report;
  EXPECT_NE(report.find("max   2000.0 us (cycle 500)"), std::string::npos) << report;
  EXPECT_NE(report.find("max   4000.0 us (cycle 900)"), std::string::npos) << report;
}

TEST(TimingTelemetry, SummarySaturates) {
  vp::TimingSnapshot s;
  s.wake_latency.record(INT64_C(1) << 62);
  s.cycles = UINT64_C(1) << 40;
  const vp::TimingSummary sum = vp::summarize(s);
  EXPECT_EQ(sum.cycles, UINT32_MAX);
  EXPECT_EQ(sum.latency_max_us, UINT32_MAX);
}

// One writer records cycles in which every field is derived from the cycle
// count; a reader takes snapshots meanwhile. Every snapshot must be
// internally consistent (all fields from the same number of cycles). The
// writer pauses briefly after every 1000 cycles, as the real loop sleeps
// between cycles, so that the reader gets through; it stops once the reader
// has 100 snapshots (or after kMaxCycles, which fails the test).
TEST(TimingTelemetry, SnapshotsAreConsistentWhileRecording) {
  vp::TimingTelemetry tel{5'000'000};
  constexpr std::uint64_t kMaxCycles = 5'000'000;
  std::atomic<bool> done{false};
  std::atomic<std::uint64_t> snapshots{0};
  std::uint64_t inconsistent = 0;
  std::thread reader([&] {
    vp::TimingSnapshot s;
    while (!done.load(std::memory_order_acquire)) {
      if (!tel.snapshot(s)) {
        continue;
      }
      const std::uint64_t n = s.cycles;
      // Cycle i: latency 1000 + i ns, compute 7 ns; every 10th late (not in the latency histogram).
      const std::uint64_t late = n / 10;
      const bool ok = s.late_ticks == late && s.wake_latency.count() == n - late && s.compute.count() == n &&
                      s.compute.sum() == static_cast<std::int64_t>(7 * n) && s.skipped_periods == 2 * late;
      inconsistent += ok ? 0 : 1;
      snapshots.fetch_add(1, std::memory_order_relaxed);
    }
  });
  std::uint64_t i = 0;
  for (; i < kMaxCycles && snapshots.load(std::memory_order_relaxed) < 100; ++i) {
    const bool late = i % 10 == 9;
    tel.record(tick(i, 1000 + static_cast<std::int64_t>(i), late, late ? 2 : 0), 7);
    if (i % 1000 == 999) {
      std::this_thread::sleep_for(std::chrono::microseconds(50));
    }
  }
  done.store(true, std::memory_order_release);
  reader.join();
  EXPECT_EQ(inconsistent, 0u);
  EXPECT_GE(snapshots.load(), 100u);
  vp::TimingSnapshot s;
  ASSERT_TRUE(tel.snapshot(s));
  EXPECT_EQ(s.cycles, i);
}
