#include "velest/platform/clock.hpp"

#include <cerrno>
#include <ctime>

namespace velest::platform {
namespace {
constexpr std::int64_t kNsPerS = 1'000'000'000;

timespec to_timespec(std::int64_t t_ns) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<decltype(ts.tv_sec)>(t_ns / kNsPerS);
  ts.tv_nsec = static_cast<decltype(ts.tv_nsec)>(t_ns % kNsPerS);
  return ts;
}
}  // namespace

std::int64_t MonotonicClock::now_ns() const noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);  // cannot fail for CLOCK_MONOTONIC with a valid pointer
  return static_cast<std::int64_t>(ts.tv_sec) * kNsPerS + static_cast<std::int64_t>(ts.tv_nsec);
}

SleepStatus MonotonicClock::sleep_until_ns(std::int64_t deadline_ns) const noexcept {
  if (deadline_ns < 0) {
    return SleepStatus::kWoke;  // CLOCK_MONOTONIC is never negative: already past
  }
  const timespec ts = to_timespec(deadline_ns);
  // clock_nanosleep returns the error number (it does not set errno).
  const int rc = clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
  return rc == EINTR ? SleepStatus::kInterrupted : SleepStatus::kWoke;
}

void SimulatedClock::set_wake_latency(std::int64_t base_ns, std::int64_t jitter_ns, std::uint64_t seed) noexcept {
  base_latency_ns_ = base_ns > 0 ? base_ns : 0;
  jitter_ns_ = jitter_ns > 0 ? jitter_ns : 0;
  rng_ = seed != 0 ? seed : 0x9e3779b97f4a7c15ULL;  // xorshift state must not be zero
}

SleepStatus SimulatedClock::sleep_until_ns(std::int64_t deadline_ns) noexcept {
  ++sleeps_;
  if (deadline_ns > now_ns_) {
    now_ns_ = deadline_ns;
  }
  std::int64_t latency = base_latency_ns_;
  if (jitter_ns_ > 0) {
    // xorshift64 (Marsaglia 2003): fixed sequence on every platform.
    rng_ ^= rng_ << 13;
    rng_ ^= rng_ >> 7;
    rng_ ^= rng_ << 17;
    latency += static_cast<std::int64_t>(rng_ % (static_cast<std::uint64_t>(jitter_ns_) + 1));
  }
  now_ns_ += latency;
  return SleepStatus::kWoke;
}

}  // namespace velest::platform
