#include "velest/platform/signals.hpp"

#include <cerrno>
#include <csignal>
#include <cstring>

namespace velest::platform {
namespace {
std::atomic<StopFlag*> g_target{nullptr};
static_assert(std::atomic<StopFlag*>::is_always_lock_free);

extern "C" void on_stop_signal(int sig) {
  StopFlag* flag = g_target.load(std::memory_order_acquire);
  if (flag == nullptr) {
    return;
  }
  if (flag->stop_requested()) {
    // Second request: let the default action (termination) happen.
    std::signal(sig, SIG_DFL);
    std::raise(sig);
    return;
  }
  flag->request_stop(sig);
}
}  // namespace

StopFlag& process_stop_flag() noexcept {
  static StopFlag flag;
  return flag;
}

std::string install_stop_handlers(StopFlag& flag) {
  g_target.store(&flag, std::memory_order_release);
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: blocking calls return EINTR so the stop is seen at once
  for (const int sig : {SIGINT, SIGTERM}) {
    if (sigaction(sig, &sa, nullptr) != 0) {
      const int err = errno;
      return std::string{"sigaction("} + (sig == SIGINT ? "SIGINT" : "SIGTERM") + ") failed: " + std::strerror(err);
    }
  }
  return {};
}

void remove_stop_handlers() noexcept {
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  g_target.store(nullptr, std::memory_order_release);
}

}  // namespace velest::platform
