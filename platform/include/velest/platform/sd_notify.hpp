#pragma once
/// @file
/// systemd's notification protocol without libsystemd: datagrams such as
/// "READY=1" or "WATCHDOG=1" sent to the AF_UNIX socket named by
/// $NOTIFY_SOCKET (a path, or "@name" for the abstract namespace). Used by
/// velest.service (Type=notify, WatchdogSec=): READY=1 once the loop runs,
/// WATCHDOG=1 at half the watchdog interval from the loop, STOPPING=1 on the
/// way out. Without $NOTIFY_SOCKET every call is a no-op returning false.
///
/// The socket is opened and the address built once, in the constructor; a
/// ping is one non-blocking sendto() of a constant datagram (no allocation,
/// never blocks: if the socket buffer is full the ping is dropped and counted).

#include <sys/socket.h>
#include <sys/un.h>

#include <cstdint>
#include <string>
#include <string_view>

#include "velest/platform/realtime.hpp"

namespace velest::platform {

class SystemdNotifier {
 public:
  /// Disabled notifier.
  SystemdNotifier() noexcept = default;
  /// `socket`: a path or "@abstract-name". `watchdog_usec` 0: no watchdog.
  explicit SystemdNotifier(std::string_view socket, std::int64_t watchdog_usec = 0);
  /// From $NOTIFY_SOCKET, $WATCHDOG_USEC and $WATCHDOG_PID (the watchdog is
  /// off when WATCHDOG_PID names another process), as sd_watchdog_enabled() does.
  [[nodiscard]] static SystemdNotifier from_environment();

  SystemdNotifier(SystemdNotifier&& other) noexcept;
  SystemdNotifier& operator=(SystemdNotifier&& other) noexcept;
  SystemdNotifier(const SystemdNotifier&) = delete;
  SystemdNotifier& operator=(const SystemdNotifier&) = delete;
  ~SystemdNotifier();

  [[nodiscard]] bool enabled() const noexcept { return fd_ >= 0; }
  /// Why a requested notifier is disabled ("" if enabled or not requested).
  [[nodiscard]] const std::string& error() const noexcept { return error_; }
  /// The watchdog timeout (0: no watchdog). Ping at least twice per timeout.
  [[nodiscard]] std::int64_t watchdog_timeout_ns() const noexcept { return watchdog_ns_; }

  /// Sends one state datagram ("READY=1", "STOPPING=1", "STATUS=...").
  bool notify(std::string_view state) noexcept;
  bool ready() noexcept { return notify("READY=1"); }
  bool stopping() noexcept { return notify("STOPPING=1"); }

  /// Sends "WATCHDOG=1" if the watchdog is on and half its timeout has passed
  /// since the last ping (the first call always pings). `now_ns`: any
  /// monotonic time. Returns true when a ping was sent.
  VELEST_RT bool ping_watchdog_if_due(std::int64_t now_ns) noexcept;
  [[nodiscard]] std::uint64_t pings() const noexcept { return pings_; }
  [[nodiscard]] std::uint64_t failed_sends() const noexcept { return failed_; }

 private:
  VELEST_RT bool send(const char* data, std::size_t size) noexcept;
  void close_socket() noexcept;

  int fd_ = -1;
  sockaddr_un addr_{};
  socklen_t addr_len_ = 0;
  std::int64_t watchdog_ns_ = 0;
  std::int64_t last_ping_ns_ = 0;
  bool pinged_ = false;
  std::uint64_t pings_ = 0;
  std::uint64_t failed_ = 0;
  std::string error_;
};

}  // namespace velest::platform
