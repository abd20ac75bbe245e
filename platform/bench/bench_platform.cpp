// Cost of the platform pieces on the cyclic path: reading the clock, a timer
// wait on simulated time, recording a cycle into the telemetry, percentiles,
// and a reader's snapshot.
#include <benchmark/benchmark.h>

#include <cstdint>

#include "velest/platform/clock.hpp"
#include "velest/platform/periodic.hpp"
#include "velest/platform/telemetry.hpp"

namespace vp = velest::platform;

static void BM_MonotonicNow(benchmark::State& state) {
  const vp::MonotonicClock clock;
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores): Google Benchmark loop variable
    benchmark::DoNotOptimize(clock.now_ns());
  }
}
BENCHMARK(BM_MonotonicNow);

static void BM_PeriodicWaitSimulated(benchmark::State& state) {
  vp::SimulatedClock clock;
  clock.set_wake_latency(1000, 50'000);
  vp::PeriodicTimer timer{clock, vp::PeriodicConfig{}};
  timer.start_at(0);
  vp::Tick t;
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores): Google Benchmark loop variable
    benchmark::DoNotOptimize(timer.wait(t));
    benchmark::DoNotOptimize(t);
  }
}
BENCHMARK(BM_PeriodicWaitSimulated);

static void BM_HistogramRecord(benchmark::State& state) {
  vp::Histogram h;
  std::int64_t v = 38'000;
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores): Google Benchmark loop variable
    h.record(v);
    v = (v * 1103515245 + 12345) & 0xfffff;
  }
  benchmark::DoNotOptimize(h.count());
}
BENCHMARK(BM_HistogramRecord);

static void BM_TelemetryRecord(benchmark::State& state) {
  vp::TimingTelemetry tel{5'000'000};
  vp::Tick t;
  std::int64_t v = 38'000;
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores): Google Benchmark loop variable
    t.latency_ns = v;
    ++t.index;
    tel.record(t, v * 3);
    v = (v * 1103515245 + 12345) & 0xfffff;
  }
  benchmark::DoNotOptimize(tel.summary());
}
BENCHMARK(BM_TelemetryRecord);

static void BM_Percentile(benchmark::State& state) {
  vp::Histogram h;
  for (std::int64_t i = 0; i < 100'000; ++i) {
    h.record(30'000 + (i * 7919) % 60'000);
  }
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores): Google Benchmark loop variable
    benchmark::DoNotOptimize(h.percentile(99.0));
  }
}
BENCHMARK(BM_Percentile);

static void BM_TelemetrySnapshot(benchmark::State& state) {
  vp::TimingTelemetry tel{5'000'000};
  vp::Tick t;
  for (int i = 0; i < 1000; ++i) {
    t.latency_ns = 30'000 + i;
    tel.record(t, 1'000'000);
  }
  vp::TimingSnapshot s;
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores): Google Benchmark loop variable
    benchmark::DoNotOptimize(tel.snapshot(s));
  }
}
BENCHMARK(BM_TelemetrySnapshot);

static void BM_TelemetrySummary(benchmark::State& state) {
  vp::TimingTelemetry tel{5'000'000};
  vp::Tick t;
  for (int i = 0; i < 1000; ++i) {
    t.latency_ns = 30'000 + i;
    tel.record(t, 1'000'000);
  }
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores): Google Benchmark loop variable
    benchmark::DoNotOptimize(tel.summary());
  }
}
BENCHMARK(BM_TelemetrySummary);

BENCHMARK_MAIN();
