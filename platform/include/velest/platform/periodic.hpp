#pragma once
/// @file
/// A periodic timer on absolute deadlines, for the 200 Hz loop.
///
/// Deadline k is `epoch + floor(k * num_ns / den)`: computed from the cycle
/// index, never accumulated, so the loop cannot drift, and a rate that is not
/// a whole number of nanoseconds (3 Hz) is still exact over any run length.
///
/// Overruns and the catch-up policy. `wait()` first reads the clock. If the
/// next deadline is still ahead it sleeps until it (an on-time tick). If the
/// deadline has already passed, the previous cycle overran: the tick is *late*
/// and is returned at once, without sleeping. If more deadlines have passed
/// meanwhile, the catch-up policy decides which ticks run:
/// - `max_catch_up = 0` (default, the car): skip to the latest passed
///   deadline; the ones before it are counted as skipped and get no tick. The
///   estimator sees the gap in `Tick::skipped` and the grid stays aligned.
/// - `max_catch_up = n > 0` (replays that must process every period): run up to
///   n of the missed ticks back to back, without sleeping; only deadlines
///   beyond that are skipped.
/// Counters: `late_ticks` (ticks that started after their deadline),
/// `skipped_periods` (deadlines that got no tick), `interrupted_sleeps`.

#include <cstdint>

#include "velest/platform/clock.hpp"
#include "velest/platform/realtime.hpp"

namespace velest::platform {

/// A period of `num_ns / den` nanoseconds (exact rational).
struct Period {
  std::int64_t num_ns = 5'000'000;
  std::int64_t den = 1;

  [[nodiscard]] static constexpr Period from_ns(std::int64_t period_ns) noexcept { return {period_ns, 1}; }
  [[nodiscard]] static constexpr Period from_hz(std::int64_t rate_hz) noexcept { return {1'000'000'000, rate_hz}; }

  /// num and den positive, at most 1 GHz, and the index arithmetic cannot
  /// overflow ((den - 1) * num_ns < 2^62).
  [[nodiscard]] constexpr bool valid() const noexcept {
    return num_ns > 0 && den > 0 && den <= 1'000'000'000 && num_ns >= den && num_ns <= (INT64_C(1) << 62) / den;
  }
  /// Nominal period rounded down to whole nanoseconds.
  [[nodiscard]] constexpr std::int64_t nominal_ns() const noexcept { return num_ns / den; }
  /// Offset of deadline k from the epoch: floor(k * num_ns / den), exact.
  [[nodiscard]] constexpr std::int64_t offset_ns(std::int64_t k) const noexcept {
    return (k / den) * num_ns + ((k % den) * num_ns) / den;
  }
  /// The largest k >= 0 with offset_ns(k) <= t_ns (t_ns >= 0).
  [[nodiscard]] constexpr std::int64_t index_at_or_before(std::int64_t t_ns) const noexcept {
    std::int64_t k = (t_ns / num_ns) * den + ((t_ns % num_ns) * den) / num_ns;
    // The estimate is within one of the answer; fix it up (bounded: two steps).
    if (offset_ns(k + 1) <= t_ns) {
      ++k;
    }
    if (k > 0 && offset_ns(k) > t_ns) {
      --k;
    }
    return k;
  }
};

struct PeriodicConfig {
  Period period = Period::from_hz(200);
  /// Missed ticks run back to back before skipping (0: skip to the latest).
  std::uint32_t max_catch_up = 0;
};

/// One cycle of the loop, as returned by `PeriodicTimer::wait()`.
struct Tick {
  std::uint64_t index = 0;       ///< cycle index since start (deadline index)
  std::int64_t deadline_ns = 0;  ///< when this cycle should have started
  std::int64_t wake_ns = 0;      ///< clock time when wait() returned
  std::int64_t latency_ns = 0;   ///< wake_ns - deadline_ns (late ticks: how late)
  std::uint32_t skipped = 0;     ///< deadlines dropped just before this tick
  bool late = false;             ///< no sleep: the deadline had passed (previous cycle overran)
};

enum class WaitStatus : std::uint8_t {
  kTick,         ///< `out` holds the next tick
  kInterrupted,  ///< a signal interrupted the sleep; no tick consumed, call again
};

struct PeriodicCounters {
  std::uint64_t ticks = 0;
  std::uint64_t late_ticks = 0;
  std::uint64_t skipped_periods = 0;
  std::uint64_t interrupted_sleeps = 0;
};

template <LoopClock C>
class PeriodicTimer {
 public:
  /// `config.period` must be valid() (checked by the caller at start-up).
  PeriodicTimer(C& clock, const PeriodicConfig& config) noexcept : clock_{clock}, config_{config} {}

  /// First tick (index 0) one period from now.
  void start() noexcept { start_at(clock_.now_ns() + config_.period.offset_ns(1)); }
  /// First tick (index 0) at `epoch_ns`; tick k at epoch + period.offset_ns(k).
  void start_at(std::int64_t epoch_ns) noexcept {
    epoch_ns_ = epoch_ns;
    next_ = 0;
    counters_ = {};
  }

  [[nodiscard]] std::int64_t deadline_ns(std::uint64_t index) const noexcept {
    return epoch_ns_ + config_.period.offset_ns(static_cast<std::int64_t>(index));
  }
  [[nodiscard]] std::uint64_t next_index() const noexcept { return static_cast<std::uint64_t>(next_); }
  [[nodiscard]] const PeriodicCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] const PeriodicConfig& config() const noexcept { return config_; }
  [[nodiscard]] C& clock() noexcept { return clock_; }

  /// Waits for the next deadline (see the file comment for late ticks).
  VELEST_RT WaitStatus wait(Tick& out) noexcept {
    const std::int64_t deadline = epoch_ns_ + config_.period.offset_ns(next_);
    std::int64_t now = clock_.now_ns();
    std::uint32_t skipped = 0;
    bool late = false;
    std::int64_t index = next_;
    if (now < deadline) {
      if (clock_.sleep_until_ns(deadline) == SleepStatus::kInterrupted) {
        ++counters_.interrupted_sleeps;
        return WaitStatus::kInterrupted;
      }
      now = clock_.now_ns();
    } else if (now > deadline) {
      late = true;
      const std::int64_t latest = config_.period.index_at_or_before(now - epoch_ns_);
      const std::int64_t behind = latest - next_;  // deadlines passed after this one
      const auto allowed = static_cast<std::int64_t>(config_.max_catch_up);
      if (behind > allowed) {
        const std::int64_t drop = behind - allowed;
        index += drop;
        skipped = drop > INT64_C(0xffffffff) ? 0xffffffffU : static_cast<std::uint32_t>(drop);
        counters_.skipped_periods += static_cast<std::uint64_t>(drop);
      }
      ++counters_.late_ticks;
    }
    out.index = static_cast<std::uint64_t>(index);
    out.deadline_ns = epoch_ns_ + config_.period.offset_ns(index);
    out.wake_ns = now;
    out.latency_ns = now - out.deadline_ns;
    out.skipped = skipped;
    out.late = late;
    next_ = index + 1;
    ++counters_.ticks;
    return WaitStatus::kTick;
  }

 private:
  C& clock_;
  PeriodicConfig config_;
  std::int64_t epoch_ns_ = 0;
  std::int64_t next_ = 0;
  PeriodicCounters counters_{};
};

}  // namespace velest::platform
