#include "velest/platform/clock.hpp"

namespace velest::platform {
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
