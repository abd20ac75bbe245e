#pragma once
/// @file
/// The periodic loop: wait for the next deadline, run the body, record the
/// timing, until a stop is requested. The same code runs on the car
/// (`MonotonicClock`) and in replays and tests (`SimulatedClock`).
///
///   PeriodicTimer timer{clock, config};
///   TimingTelemetry telemetry{config.period.nominal_ns()};
///   timer.start();
///   run_periodic(timer, process_stop_flag(), telemetry,
///                [&](const Tick& t) noexcept { return step(t); });
///
/// The body is `bool(const Tick&) noexcept` (false: stop after this cycle) and
/// must itself be real-time safe. The stop flag is checked before every wait
/// and after an interrupted sleep, so SIGINT stops the loop within one sleep.

#include <cstdint>
#include <type_traits>

#include "velest/platform/clock.hpp"
#include "velest/platform/periodic.hpp"
#include "velest/platform/realtime.hpp"
#include "velest/platform/signals.hpp"
#include "velest/platform/telemetry.hpp"

namespace velest::platform {

enum class LoopExit : std::uint8_t {
  kStopRequested,  ///< the stop flag was set
  kBodyStopped,    ///< the body returned false
  kCycleLimit,     ///< max_cycles ticks ran
};

/// Runs `body` once per tick. `max_cycles` = 0: no limit.
template <LoopClock C, class Body>
VELEST_RT LoopExit run_periodic(PeriodicTimer<C>& timer, const StopFlag& stop, TimingTelemetry& telemetry, Body&& body,
                                std::uint64_t max_cycles = 0) noexcept {
  static_assert(std::is_nothrow_invocable_r_v<bool, Body&, const Tick&>,
                "the loop body must be bool(const Tick&) noexcept");
  Tick tick{};
  for (std::uint64_t n = 0; max_cycles == 0 || n < max_cycles;) {
    if (stop.stop_requested()) {
      return LoopExit::kStopRequested;
    }
    if (timer.wait(tick) == WaitStatus::kInterrupted) {
      continue;  // back to the stop check, then the same deadline again
    }
    const bool go_on = body(static_cast<const Tick&>(tick));
    telemetry.record(tick, timer.clock().now_ns() - tick.wake_ns);
    ++n;
    if (!go_on) {
      return LoopExit::kBodyStopped;
    }
  }
  return LoopExit::kCycleLimit;
}

}  // namespace velest::platform
