#pragma once
/// @file
/// Clocks for the periodic loop. A clock is anything that satisfies
/// `LoopClock`: it tells the time in nanoseconds and sleeps until an absolute
/// time. Two are provided:
/// - `MonotonicClock`: CLOCK_MONOTONIC, sleeping with
///   clock_nanosleep(TIMER_ABSTIME); the car and `velest replay --realtime`.
/// - `SimulatedClock`: time advances only when the program says so (a sleep
///   jumps to its deadline plus a deterministic, configurable wake-up
///   latency; `advance_ns()` simulates compute time). Replays as fast as
///   possible and tests run the same loop on it, bit for bit repeatable.
/// Times are signed 64-bit nanoseconds since the clock's epoch (292 years of
/// range), the same type on every target (also 32-bit ARM).

#include <cerrno>
#include <concepts>
#include <cstdint>
#include <ctime>

#include "velest/platform/realtime.hpp"

namespace velest::platform {

/// Result of a sleep.
enum class SleepStatus : std::uint8_t {
  kWoke,         ///< the deadline was reached (or was already in the past)
  kInterrupted,  ///< a signal handler ran (EINTR); the deadline may not be reached yet
};

/// What the periodic loop needs from a clock. Both calls are on the cyclic
/// path, so both must be noexcept.
template <class C>
concept LoopClock = requires(C& c, std::int64_t t_ns) {
  { c.now_ns() }
  noexcept->std::same_as<std::int64_t>;
  { c.sleep_until_ns(t_ns) }
  noexcept->std::same_as<SleepStatus>;
};

/// CLOCK_MONOTONIC. Stateless; `now_ns()` is a vDSO call (about 25 ns here),
/// `sleep_until_ns()` one clock_nanosleep(TIMER_ABSTIME) system call, which
/// returns kInterrupted when a signal handler ran (never restarted, see
/// signal(7)), so that a stop request is seen at once.
/// Both are inline: the path from the kernel's wake-up to reading the time
/// touches as little code as cyclictest's does.
class MonotonicClock {
 public:
  VELEST_RT [[nodiscard]] std::int64_t now_ns() const noexcept {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);  // cannot fail for CLOCK_MONOTONIC with a valid pointer
    return static_cast<std::int64_t>(ts.tv_sec) * kNsPerS + static_cast<std::int64_t>(ts.tv_nsec);
  }
  VELEST_RT SleepStatus sleep_until_ns(std::int64_t deadline_ns) const noexcept {
    if (deadline_ns < 0) {
      return SleepStatus::kWoke;  // CLOCK_MONOTONIC is never negative: already past
    }
    timespec ts{};
    ts.tv_sec = static_cast<decltype(ts.tv_sec)>(deadline_ns / kNsPerS);
    ts.tv_nsec = static_cast<decltype(ts.tv_nsec)>(deadline_ns % kNsPerS);
    // clock_nanosleep returns the error number (it does not set errno).
    return clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR ? SleepStatus::kInterrupted
                                                                                  : SleepStatus::kWoke;
  }

 private:
  static constexpr std::int64_t kNsPerS = 1'000'000'000;
};

/// Deterministic simulated time. A sleep never blocks: it sets the time to
/// max(now, deadline) + wake latency, where the wake latency is
/// `base_latency_ns` plus a pseudo-random jitter uniform in
/// [0, jitter_ns] drawn from a fixed-seed xorshift generator (the same
/// sequence on every run and platform). `advance_ns()` models compute time.
class SimulatedClock {
 public:
  explicit SimulatedClock(std::int64_t start_ns = 0) noexcept : now_ns_{start_ns} {}

  VELEST_RT [[nodiscard]] std::int64_t now_ns() const noexcept { return now_ns_; }
  VELEST_RT SleepStatus sleep_until_ns(std::int64_t deadline_ns) noexcept;

  /// Moves time forward by `dt_ns` (negative values are ignored: time never
  /// goes back).
  VELEST_RT void advance_ns(std::int64_t dt_ns) noexcept {
    if (dt_ns > 0) {
      now_ns_ += dt_ns;
    }
  }
  /// Wake-up latency model: every sleep wakes `base_ns` + U[0, jitter_ns] late.
  void set_wake_latency(std::int64_t base_ns, std::int64_t jitter_ns,
                        std::uint64_t seed = 0x9e3779b97f4a7c15ULL) noexcept;
  /// Number of sleeps so far.
  [[nodiscard]] std::uint64_t sleeps() const noexcept { return sleeps_; }

 private:
  std::int64_t now_ns_;
  std::int64_t base_latency_ns_ = 0;
  std::int64_t jitter_ns_ = 0;
  std::uint64_t rng_ = 0x9e3779b97f4a7c15ULL;
  std::uint64_t sleeps_ = 0;
};

static_assert(LoopClock<MonotonicClock>);
static_assert(LoopClock<SimulatedClock>);

}  // namespace velest::platform
