#pragma once
/// @file
/// Graceful stop: SIGINT/SIGTERM set an atomic flag that the loop polls.
///
/// `install_stop_handlers()` installs a handler (sigaction, without
/// SA_RESTART) for SIGINT and SIGTERM that records the signal in a
/// `StopFlag`. A clock_nanosleep() in progress returns EINTR at once (sleeps
/// are never restarted, see signal(7)), so the loop sees the request within
/// microseconds; a thread blocked elsewhere sees it when it next polls. A
/// second signal of either kind while a stop is already pending restores the
/// default action and re-raises it: a stuck program still dies on the second
/// Ctrl-C. The handler only does async-signal-safe things (a lock-free atomic
/// store, signal(), raise()).

#include <atomic>
#include <string>

#include "velest/platform/realtime.hpp"

namespace velest::platform {

/// A stop request, optionally with the signal that caused it.
class StopFlag {
 public:
  VELEST_RT [[nodiscard]] bool stop_requested() const noexcept {
    return reason_.load(std::memory_order_acquire) != kNotRequested;
  }
  /// `reason`: the signal number, or 0 for a request from the program.
  void request_stop(int reason = 0) noexcept { reason_.store(reason, std::memory_order_release); }
  /// The signal number of the request, 0 for a program request, -1 for none.
  [[nodiscard]] int reason() const noexcept { return reason_.load(std::memory_order_acquire); }
  void reset() noexcept { reason_.store(kNotRequested, std::memory_order_release); }

 private:
  static constexpr int kNotRequested = -1;
  std::atomic<int> reason_{kNotRequested};
  static_assert(std::atomic<int>::is_always_lock_free, "the signal handler needs a lock-free flag");
};

/// The process-wide flag that the signal handlers set by default.
StopFlag& process_stop_flag() noexcept;

/// Installs the SIGINT/SIGTERM handlers, which set `flag` (which must outlive
/// the handlers). Returns an empty string on success, otherwise a precise
/// message naming the failed call. Calling it again re-targets the handlers.
[[nodiscard]] std::string install_stop_handlers(StopFlag& flag = process_stop_flag());

/// Restores the default actions of SIGINT and SIGTERM.
void remove_stop_handlers() noexcept;

}  // namespace velest::platform
