#pragma once
/// @file
/// Timing telemetry of the periodic loop: wake-up latency and compute-time
/// histograms, worst cases, late and skipped cycles.
///
/// Histograms have fixed log-linear bins (no allocation): values below 32 ns
/// have 1 ns bins, above that each power of two is split into 32 equal bins,
/// so a bin is at most 1/32 (3.1%) of its value wide: 1 us wide at 32-64 us,
/// 32 us wide around 1.5 ms. Values of 2^37 ns (137 s) and more share the last
/// bin. Percentiles are nearest-rank, reported as the midpoint of the bin,
/// clamped to the exact observed minimum and maximum (p100 is the exact max).
///
/// Concurrency: `TimingTelemetry` has one writer (the loop thread calls
/// `record()`) and any number of readers (`snapshot()` from another thread),
/// synchronised by a sequence lock over relaxed atomics: the writer never
/// waits, a reader retries (a bounded number of times) until it has copied a
/// state that no `record()` overlapped, so every snapshot is consistent
/// (counts, sums and worst cases from the same set of cycles).

#include <array>
#include <atomic>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <string>

#include "velest/platform/periodic.hpp"
#include "velest/platform/realtime.hpp"

namespace velest::platform {

/// Fixed-bin log-linear histogram of non-negative nanosecond values
/// (negative values are recorded as 0). Plain data: single-threaded use, and
/// the type of a snapshot.
class Histogram {
 public:
  static constexpr int kSubBits = 5;
  static constexpr std::int64_t kSub = INT64_C(1) << kSubBits;  // bins per power of two
  static constexpr int kMaxExponent = 36;                       // last full octave [2^36, 2^37)
  static constexpr std::size_t kBins = static_cast<std::size_t>((kMaxExponent - kSubBits) * kSub + 2 * kSub);

  /// Bin of value `v` (clamped to [0, kBins - 1]).
  [[nodiscard]] static constexpr std::size_t bin_of(std::int64_t v) noexcept {
    if (v < kSub) {
      return v < 0 ? 0 : static_cast<std::size_t>(v);
    }
    const auto u = static_cast<std::uint64_t>(v);
    const int e = static_cast<int>(std::bit_width(u)) - 1;  // floor(log2 v), >= kSubBits here
    if (e > kMaxExponent) {
      return kBins - 1;
    }
    const int shift = e - kSubBits;
    const auto mantissa = static_cast<std::int64_t>(u >> shift);  // in [kSub, 2 kSub)
    return static_cast<std::size_t>(static_cast<std::int64_t>(shift) * kSub + mantissa);
  }
  /// Smallest value of bin `i`.
  [[nodiscard]] static constexpr std::int64_t bin_lower(std::size_t i) noexcept {
    const auto n = static_cast<std::int64_t>(i);
    if (n < kSub) {
      return n;
    }
    const std::int64_t shift = n / kSub - 1;
    return (n % kSub + kSub) << shift;
  }
  /// Width of bin `i` (values bin_lower(i) .. bin_lower(i) + width - 1).
  [[nodiscard]] static constexpr std::int64_t bin_width(std::size_t i) noexcept {
    const auto n = static_cast<std::int64_t>(i);
    return n < kSub ? 1 : (INT64_C(1) << (n / kSub - 1));
  }

  VELEST_RT void record(std::int64_t v) noexcept;
  void clear() noexcept { *this = Histogram{}; }

  [[nodiscard]] std::uint64_t count() const noexcept { return count_; }
  [[nodiscard]] std::int64_t min() const noexcept { return count_ == 0 ? 0 : min_; }
  [[nodiscard]] std::int64_t max() const noexcept { return count_ == 0 ? 0 : max_; }
  [[nodiscard]] std::int64_t sum() const noexcept { return sum_; }
  [[nodiscard]] double mean() const noexcept;
  [[nodiscard]] std::uint32_t bin_count(std::size_t i) const noexcept { return i < kBins ? bins_[i] : 0; }
  /// Nearest-rank percentile, p in [0, 100]; 0 when empty. Bounded loop over kBins.
  VELEST_RT [[nodiscard]] std::int64_t percentile(double p) const noexcept;

 private:
  friend class TimingTelemetry;
  std::array<std::uint32_t, kBins> bins_{};
  std::uint64_t count_ = 0;
  std::int64_t sum_ = 0;
  std::int64_t min_ = 0;
  std::int64_t max_ = 0;
};

/// A consistent copy of the loop's telemetry.
struct TimingSnapshot {
  Histogram wake_latency;             ///< on-time ticks: wake time - deadline (what cyclictest measures)
  Histogram compute;                  ///< every tick: end of the body - wake time
  std::uint64_t cycles = 0;           ///< ticks recorded
  std::uint64_t late_ticks = 0;       ///< overruns: ticks that started after their deadline
  std::uint64_t skipped_periods = 0;  ///< deadlines that got no tick
  std::int64_t worst_late_ns = 0;     ///< largest start delay of a late tick
  std::int64_t worst_latency_ns = 0;
  std::uint64_t worst_latency_cycle = 0;
  std::int64_t worst_compute_ns = 0;
  std::uint64_t worst_compute_cycle = 0;
  std::int64_t period_ns = 0;  ///< nominal period, for the report
};

/// Compact summary, whole microseconds (rounded, saturating), for the
/// diagnostics frame. The frame's layout and scaling come from the DBC; the
/// app saturates these to its signal widths.
struct TimingSummary {
  std::uint32_t cycles = 0;
  std::uint32_t late_ticks = 0;
  std::uint32_t skipped_periods = 0;
  std::uint32_t latency_p50_us = 0;
  std::uint32_t latency_p99_us = 0;
  std::uint32_t latency_max_us = 0;
  std::uint32_t compute_p50_us = 0;
  std::uint32_t compute_p99_us = 0;
  std::uint32_t compute_max_us = 0;
};

/// Summary of a snapshot. Bounded (a few passes over the bins), no allocation.
VELEST_RT [[nodiscard]] TimingSummary summarize(const TimingSnapshot& s) noexcept;

/// Multi-line human-readable report (for the end of a run). Not for the cyclic path.
[[nodiscard]] std::string format_timing_report(const TimingSnapshot& s);

/// Single-writer, multi-reader timing telemetry (see the file comment).
class TimingTelemetry {
 public:
  explicit TimingTelemetry(std::int64_t period_ns = 0) noexcept : period_ns_{period_ns} {}
  TimingTelemetry(const TimingTelemetry&) = delete;
  TimingTelemetry& operator=(const TimingTelemetry&) = delete;
  ~TimingTelemetry() = default;
  TimingTelemetry(TimingTelemetry&&) = delete;
  TimingTelemetry& operator=(TimingTelemetry&&) = delete;

  /// Writer only. Records one cycle: its tick and the body's compute time.
  VELEST_RT void record(const Tick& tick, std::int64_t compute_ns) noexcept;
  /// Any thread: consistent copy into `out`. Returns false (and leaves a
  /// possibly torn `out`) only if the writer kept overlapping for
  /// kMaxSnapshotTries attempts, which a 200 Hz writer cannot do.
  bool snapshot(TimingSnapshot& out) const noexcept;
  static constexpr int kMaxSnapshotTries = 1000;
  /// Writer only: summary of the live data without the copy. Bounded.
  VELEST_RT [[nodiscard]] TimingSummary summary() const noexcept;

 private:
  struct LiveHistogram {
    std::array<std::atomic<std::uint32_t>, Histogram::kBins> bins{};
    std::atomic<std::uint64_t> count{0};
    std::atomic<std::int64_t> sum{0};
    std::atomic<std::int64_t> min{0};
    std::atomic<std::int64_t> max{0};
    void record(std::int64_t v) noexcept;
    void copy_to(Histogram& h) const noexcept;
  };
  void copy_to(TimingSnapshot& out) const noexcept;

  std::atomic<std::uint32_t> seq_{0};
  LiveHistogram latency_;
  LiveHistogram compute_;
  std::atomic<std::uint64_t> cycles_{0};
  std::atomic<std::uint64_t> late_{0};
  std::atomic<std::uint64_t> skipped_{0};
  std::atomic<std::int64_t> worst_late_{0};
  std::atomic<std::int64_t> worst_latency_{0};
  std::atomic<std::uint64_t> worst_latency_cycle_{0};
  std::atomic<std::int64_t> worst_compute_{0};
  std::atomic<std::uint64_t> worst_compute_cycle_{0};
  std::int64_t period_ns_;
};

static_assert(std::atomic<std::uint64_t>::is_always_lock_free, "64-bit atomics must be lock-free on the target");
static_assert(std::atomic<std::int64_t>::is_always_lock_free, "64-bit atomics must be lock-free on the target");

}  // namespace velest::platform
