#pragma once
/// @file
/// The time of velest's input, as the loops that feed the pipeline see it:
/// the receive stamps of `velest run` (CLOCK_REALTIME) and a log's stamps in
/// `velest replay`. Two things must not be integrated through:
/// - a gap: no frame for longer than `[estimator] max_gap_s` (a log cut and
///   joined, a bus that came back after minutes). The grid jumps to the first
///   instant at or after the next frame and the estimator starts over
///   (Pipeline::reset); without it a replay of a one-hour gap runs 720,000
///   empty cycles, and one frame stamped in the year 2100 makes it run for ever.
/// - a jump back of the stamps' clock by more than max_gap_s: handled the same
///   way (the grid jumps back to the frame).
/// Frames stamped slightly backwards (less than max_gap_s) are no jump; the
/// candump cursor counts them and drops those whose cycle has already run.
/// The grid keeps its phase: every shift is a whole number of periods.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "velest/estimation/samples.hpp"
#include "velest/platform/realtime.hpp"

namespace velest::app {

/// The whole number of `period_ns` that moves grid instant `t_ns` to the first
/// instant of the same grid at or after `stamp_ns` (negative when it is earlier).
VELEST_RT [[nodiscard]] constexpr estimation::TimeNs grid_shift_to(estimation::TimeNs t_ns, estimation::TimeNs stamp_ns,
                                                                   estimation::TimeNs period_ns) noexcept {
  const estimation::TimeNs d = stamp_ns - t_ns;
  estimation::TimeNs q = d / period_ns;  // truncates towards zero
  if (q * period_ns < d) {
    ++q;  // ceil for a positive remainder
  }
  return q * period_ns;
}

/// Detects gaps and jumps back in a log's time, cycle by cycle, and keeps the
/// counts and the first occurrence for the summary.
class LogTimeGuard {
 public:
  /// `max_gap_ns` <= 0: nothing is ever a gap.
  LogTimeGuard(estimation::TimeNs max_gap_ns, estimation::TimeNs period_ns) noexcept
      : max_gap_{max_gap_ns}, period_{period_ns} {}

  /// Before the cycle at `t_ns`, whose next input is stamped `next_ns` (line
  /// `line` of the log): the grid shift to apply, 0 when none. Non-zero means
  /// a gap (positive) or a jump back (negative): the caller shifts the grid
  /// by it and resets the pipeline before the cycle.
  VELEST_RT [[nodiscard]] estimation::TimeNs check(estimation::TimeNs t_ns, estimation::TimeNs next_ns,
                                                   std::size_t line) noexcept {
    if (max_gap_ <= 0 || (next_ns - t_ns <= max_gap_ && t_ns - next_ns <= max_gap_)) {
      return 0;
    }
    const estimation::TimeNs shift = grid_shift_to(t_ns, next_ns, period_);
    if (gaps_ + jumps_back_ == 0) {
      first_line_ = line;
      first_delta_ = next_ns - t_ns;
    }
    ++(shift > 0 ? gaps_ : jumps_back_);
    return shift;
  }

  [[nodiscard]] std::uint64_t gaps() const noexcept { return gaps_; }
  [[nodiscard]] std::uint64_t jumps_back() const noexcept { return jumps_back_; }
  /// The first gap or jump: the line of the frame after it, and that frame's
  /// stamp minus the cycle's instant (negative for a jump back).
  [[nodiscard]] std::size_t first_line() const noexcept { return first_line_; }
  [[nodiscard]] estimation::TimeNs first_delta_ns() const noexcept { return first_delta_; }

 private:
  estimation::TimeNs max_gap_;
  estimation::TimeNs period_;
  std::uint64_t gaps_{0};
  std::uint64_t jumps_back_{0};
  std::size_t first_line_{0};
  estimation::TimeNs first_delta_{0};
};

/// `velest run`: the grid sits on the receive stamps' clock (CLOCK_REALTIME)
/// through an offset from the loop's clock (CLOCK_MONOTONIC) measured at start.
/// When the wall clock is stepped (NTP, GNSS time, an operator), the stamps
/// move against the grid. Given the offset in use and one just measured: the
/// whole number of periods to add to the offset, 0 when they differ by less
/// than a period (measurement jitter, slewing).
VELEST_RT [[nodiscard]] constexpr estimation::TimeNs clock_step_shift(estimation::TimeNs offset_in_use_ns,
                                                                      estimation::TimeNs measured_ns,
                                                                      estimation::TimeNs period_ns) noexcept {
  const estimation::TimeNs d = measured_ns - offset_in_use_ns;
  if (d < period_ns && -d < period_ns) {
    return 0;
  }
  const estimation::TimeNs half = period_ns / 2;
  return (d >= 0 ? (d + half) / period_ns : -((-d + half) / period_ns)) * period_ns;
}

/// `velest replay --cycles-at`: grid instants, one per line in seconds since
/// the epoch (to the microsecond, as candump's stamps), blank lines and `#`
/// comments skipped; returned sorted. A line that is not such a number (NaN,
/// negative, beyond the year 2255, trailing text) is an error naming it:
/// `error` gets "line <n>: <why>". Start-up only (allocates).
[[nodiscard]] std::optional<std::vector<estimation::TimeNs>> parse_instants(std::string_view text, std::string& error);
/// The same from a file (`error` also says when it cannot be read).
[[nodiscard]] std::optional<std::vector<estimation::TimeNs>> read_instants(const std::string& path, std::string& error);

}  // namespace velest::app
