#include "velest/platform/telemetry.hpp"

#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <limits>

namespace velest::platform {

void Histogram::record(std::int64_t v) noexcept {
  if (v < 0) {
    v = 0;
  }
  ++bins_[bin_of(v)];
  if (count_ == 0 || v < min_) {
    min_ = v;
  }
  if (count_ == 0 || v > max_) {
    max_ = v;
  }
  ++count_;
  sum_ += v;
}

double Histogram::mean() const noexcept {
  return count_ == 0 ? 0.0 : static_cast<double>(sum_) / static_cast<double>(count_);
}

std::int64_t Histogram::percentile(double p) const noexcept {
  if (count_ == 0) {
    return 0;
  }
  if (!(p > 0.0)) {
    return min_;  // also NaN
  }
  if (p >= 100.0) {
    return max_;
  }
  // Nearest rank: the smallest value with at least ceil(p/100 * n) samples at or below it.
  const double exact_rank = std::ceil(p / 100.0 * static_cast<double>(count_));
  auto rank = static_cast<std::uint64_t>(exact_rank);
  if (rank < 1) {
    rank = 1;
  }
  std::uint64_t seen = 0;
  for (std::size_t i = 0; i < kBins; ++i) {
    seen += bins_[i];
    if (seen >= rank) {
      const std::int64_t mid = bin_lower(i) + (bin_width(i) - 1) / 2;
      return mid < min_ ? min_ : (mid > max_ ? max_ : mid);
    }
  }
  return max_;  // unreachable when the counts are consistent
}

void TimingTelemetry::LiveHistogram::record(std::int64_t v) noexcept {
  if (v < 0) {
    v = 0;
  }
  auto& bin = bins[Histogram::bin_of(v)];
  // Single writer: load + store, no read-modify-write needed.
  bin.store(bin.load(std::memory_order_relaxed) + 1, std::memory_order_release);
  const std::uint64_t n = count.load(std::memory_order_relaxed);
  if (n == 0 || v < min.load(std::memory_order_relaxed)) {
    min.store(v, std::memory_order_release);
  }
  if (n == 0 || v > max.load(std::memory_order_relaxed)) {
    max.store(v, std::memory_order_release);
  }
  count.store(n + 1, std::memory_order_release);
  sum.store(sum.load(std::memory_order_relaxed) + v, std::memory_order_release);
}

void TimingTelemetry::LiveHistogram::copy_to(Histogram& h) const noexcept {
  for (std::size_t i = 0; i < Histogram::kBins; ++i) {
    h.bins_[i] = bins[i].load(std::memory_order_acquire);
  }
  h.count_ = count.load(std::memory_order_acquire);
  h.sum_ = sum.load(std::memory_order_acquire);
  h.min_ = min.load(std::memory_order_acquire);
  h.max_ = max.load(std::memory_order_acquire);
}

void TimingTelemetry::record(const Tick& tick, std::int64_t compute_ns) noexcept {
  // Sequence lock, writer side: odd while writing. Fence-free form (Boehm,
  // "Can seqlocks get along with programming language memory models?", 2012):
  // data stores are release, so a reader whose acquire load sees one of them
  // then sees seq_ >= s + 1 and discards its copy. (ThreadSanitizer does not
  // model fences; x86 pays nothing for either form.)
  const std::uint32_t s = seq_.load(std::memory_order_relaxed);
  seq_.store(s + 1, std::memory_order_release);

  const std::uint64_t cycle = tick.index;
  if (tick.late) {
    late_.store(late_.load(std::memory_order_relaxed) + 1, std::memory_order_release);
    if (tick.latency_ns > worst_late_.load(std::memory_order_relaxed)) {
      worst_late_.store(tick.latency_ns, std::memory_order_release);
    }
  } else {
    latency_.record(tick.latency_ns);
    if (tick.latency_ns > worst_latency_.load(std::memory_order_relaxed)) {
      worst_latency_.store(tick.latency_ns, std::memory_order_release);
      worst_latency_cycle_.store(cycle, std::memory_order_release);
    }
  }
  compute_.record(compute_ns);
  if (compute_ns > worst_compute_.load(std::memory_order_relaxed)) {
    worst_compute_.store(compute_ns, std::memory_order_release);
    worst_compute_cycle_.store(cycle, std::memory_order_release);
  }
  if (tick.skipped > 0) {
    skipped_.store(skipped_.load(std::memory_order_relaxed) + tick.skipped, std::memory_order_release);
  }
  cycles_.store(cycles_.load(std::memory_order_relaxed) + 1, std::memory_order_release);

  seq_.store(s + 2, std::memory_order_release);
}

void TimingTelemetry::copy_to(TimingSnapshot& out) const noexcept {
  latency_.copy_to(out.wake_latency);
  compute_.copy_to(out.compute);
  out.cycles = cycles_.load(std::memory_order_acquire);
  out.late_ticks = late_.load(std::memory_order_acquire);
  out.skipped_periods = skipped_.load(std::memory_order_acquire);
  out.worst_late_ns = worst_late_.load(std::memory_order_acquire);
  out.worst_latency_ns = worst_latency_.load(std::memory_order_acquire);
  out.worst_latency_cycle = worst_latency_cycle_.load(std::memory_order_acquire);
  out.worst_compute_ns = worst_compute_.load(std::memory_order_acquire);
  out.worst_compute_cycle = worst_compute_cycle_.load(std::memory_order_acquire);
  out.period_ns = period_ns_;
}

bool TimingTelemetry::snapshot(TimingSnapshot& out) const noexcept {
  for (int attempt = 0; attempt < kMaxSnapshotTries; ++attempt) {
    const std::uint32_t before = seq_.load(std::memory_order_acquire);
    if ((before & 1U) != 0) {
      continue;  // a record() is in progress
    }
    copy_to(out);  // acquire loads: the seq_ load below cannot move above them
    if (seq_.load(std::memory_order_relaxed) == before) {
      return true;
    }
  }
  return false;
}

TimingSummary TimingTelemetry::summary() const noexcept {
  TimingSnapshot s;
  copy_to(s);  // the writer's own data: no concurrent writes, no retry needed
  return summarize(s);
}

namespace {
std::uint32_t to_us(std::int64_t ns) noexcept {
  if (ns <= 0) {
    return 0;
  }
  const std::int64_t us = (ns + 500) / 1000;
  return us > std::numeric_limits<std::uint32_t>::max() ? std::numeric_limits<std::uint32_t>::max()
                                                        : static_cast<std::uint32_t>(us);
}
std::uint32_t saturate(std::uint64_t n) noexcept {
  return n > std::numeric_limits<std::uint32_t>::max() ? std::numeric_limits<std::uint32_t>::max()
                                                       : static_cast<std::uint32_t>(n);
}
double us(std::int64_t ns) { return static_cast<double>(ns) / 1000.0; }
}  // namespace

TimingSummary summarize(const TimingSnapshot& s) noexcept {
  TimingSummary r;
  r.cycles = saturate(s.cycles);
  r.late_ticks = saturate(s.late_ticks);
  r.skipped_periods = saturate(s.skipped_periods);
  r.latency_p50_us = to_us(s.wake_latency.percentile(50.0));
  r.latency_p99_us = to_us(s.wake_latency.percentile(99.0));
  r.latency_max_us = to_us(s.wake_latency.max());
  r.compute_p50_us = to_us(s.compute.percentile(50.0));
  r.compute_p99_us = to_us(s.compute.percentile(99.0));
  r.compute_max_us = to_us(s.compute.max());
  return r;
}

std::string format_timing_report(const TimingSnapshot& s) {
  std::string out;
  char line[256];
  const double period_ms = static_cast<double>(s.period_ns) / 1e6;
  const double rate_hz = s.period_ns > 0 ? 1e9 / static_cast<double>(s.period_ns) : 0.0;
  std::snprintf(line, sizeof line,
                "timing: %" PRIu64 " cycles at %.3f ms (%.1f Hz); %" PRIu64
                " late (overruns, worst %.1f us late), %" PRIu64 " periods skipped\n",
                s.cycles, period_ms, rate_hz, s.late_ticks, us(s.worst_late_ns), s.skipped_periods);
  out += line;
  const auto hist_line = [&](const char* name, const Histogram& h, std::uint64_t worst_cycle) {
    if (h.count() == 0) {
      std::snprintf(line, sizeof line, "  %-16s no samples\n", name);
    } else {
      std::snprintf(line, sizeof line,
                    "  %-16s n %-9" PRIu64 " min %8.1f  p50 %8.1f  p99 %8.1f  p99.9 %8.1f  max %8.1f us (cycle %" PRIu64
                    ")  mean %.1f us\n",
                    name, h.count(), us(h.min()), us(h.percentile(50.0)), us(h.percentile(99.0)),
                    us(h.percentile(99.9)), us(h.max()), worst_cycle, h.mean() / 1000.0);
    }
    out += line;
  };
  hist_line("wake-up latency", s.wake_latency, s.worst_latency_cycle);
  hist_line("compute time", s.compute, s.worst_compute_cycle);
  return out;
}

}  // namespace velest::platform
