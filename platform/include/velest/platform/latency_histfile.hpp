#pragma once
/// @file
/// Wake-up latency in 1 us bins, written in cyclictest's --histfile format,
/// so that velest's loop and cyclictest (rt-tests) are compared from the same
/// kind of file with the same percentile code
/// (tools/bench/loop-latency-vs-cyclictest.sh). The bins are allocated at
/// start-up; record() is real-time safe.

#include <cstdint>
#include <cstdio>
#include <vector>

#include "velest/platform/periodic.hpp"
#include "velest/platform/realtime.hpp"
#include "velest/platform/telemetry.hpp"

namespace velest::platform {

class LatencyHistfile {
 public:
  static constexpr std::size_t kDefaultRangeUs = 100'000;  ///< cyclictest -h 100000

  /// `range_us` bins of 1 us (cyclictest -h); allocates them (start-up only).
  explicit LatencyHistfile(std::size_t range_us) : bins_(range_us, 0) {}

  /// On-time ticks only, as cyclictest counts them (a late tick did not sleep).
  VELEST_RT void record(const Tick& t) noexcept {
    if (t.late) {
      return;
    }
    const std::int64_t us = t.latency_ns / 1000;
    if (us >= 0 && us < static_cast<std::int64_t>(bins_.size())) {
      ++bins_[static_cast<std::size_t>(us)];
    } else {
      ++overflows_;
    }
  }

  /// Writes the file; min/avg/max from `wake` (the loop's own telemetry). False on an I/O error.
  bool write(std::FILE* f, const Histogram& wake) const;
  /// Same, to `path`; false (errno set) if it cannot be written.
  bool write(const char* path, const Histogram& wake) const;

 private:
  std::vector<std::uint32_t> bins_;
  std::uint64_t overflows_{0};
};

}  // namespace velest::platform
