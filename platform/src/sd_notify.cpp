#include "velest/platform/sd_notify.hpp"

#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <utility>

namespace velest::platform {

SystemdNotifier::SystemdNotifier(std::string_view socket_name, std::int64_t watchdog_usec)
    : watchdog_ns_{watchdog_usec > 0 ? watchdog_usec * 1000 : 0} {
  if (socket_name.empty()) {
    return;
  }
  const bool abstract = socket_name.front() == '@';
  // A path needs its terminating NUL inside sun_path; an abstract name does not.
  if (socket_name.size() + (abstract ? 0 : 1) > sizeof addr_.sun_path) {
    error_ = "NOTIFY_SOCKET '" + std::string{socket_name} + "' is longer than " +
             std::to_string(sizeof addr_.sun_path - 1) + " bytes";
    watchdog_ns_ = 0;
    return;
  }
  if (socket_name.front() != '/' && !abstract) {
    error_ = "NOTIFY_SOCKET '" + std::string{socket_name} + "' is neither an absolute path nor '@name'";
    watchdog_ns_ = 0;
    return;
  }
  addr_.sun_family = AF_UNIX;
  std::memcpy(addr_.sun_path, socket_name.data(), socket_name.size());
  if (abstract) {
    addr_.sun_path[0] = '\0';
  }
  addr_len_ = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + socket_name.size() + (abstract ? 0 : 1));
  fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) {
    error_ = std::string{"socket(AF_UNIX, SOCK_DGRAM) failed: "} + std::strerror(errno);
    watchdog_ns_ = 0;
  }
}

SystemdNotifier SystemdNotifier::from_environment() {
  const char* socket_name = std::getenv("NOTIFY_SOCKET");
  if (socket_name == nullptr || *socket_name == '\0') {
    return SystemdNotifier{};
  }
  std::int64_t usec = 0;
  if (const char* w = std::getenv("WATCHDOG_USEC"); w != nullptr) {
    const std::string_view s{w};
    const auto r = std::from_chars(s.data(), s.data() + s.size(), usec);
    if (r.ec != std::errc{} || r.ptr != s.data() + s.size() || usec < 0) {
      usec = 0;
    }
  }
  if (const char* p = std::getenv("WATCHDOG_PID"); p != nullptr && usec > 0) {
    long pid = 0;
    const std::string_view s{p};
    const auto r = std::from_chars(s.data(), s.data() + s.size(), pid);
    if (r.ec != std::errc{} || pid != static_cast<long>(getpid())) {
      usec = 0;  // the watchdog is meant for another process
    }
  }
  return SystemdNotifier{socket_name, usec};
}

SystemdNotifier::SystemdNotifier(SystemdNotifier&& other) noexcept
    : fd_{std::exchange(other.fd_, -1)},
      addr_{other.addr_},
      addr_len_{other.addr_len_},
      watchdog_ns_{other.watchdog_ns_},
      last_ping_ns_{other.last_ping_ns_},
      pinged_{other.pinged_},
      pings_{other.pings_},
      failed_{other.failed_},
      error_{std::move(other.error_)} {}

SystemdNotifier& SystemdNotifier::operator=(SystemdNotifier&& other) noexcept {
  if (this != &other) {
    close_socket();
    fd_ = std::exchange(other.fd_, -1);
    addr_ = other.addr_;
    addr_len_ = other.addr_len_;
    watchdog_ns_ = other.watchdog_ns_;
    last_ping_ns_ = other.last_ping_ns_;
    pinged_ = other.pinged_;
    pings_ = other.pings_;
    failed_ = other.failed_;
    error_ = std::move(other.error_);
  }
  return *this;
}

SystemdNotifier::~SystemdNotifier() { close_socket(); }

void SystemdNotifier::close_socket() noexcept {
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
}

bool SystemdNotifier::send(const char* data, std::size_t size) noexcept {
  if (fd_ < 0) {
    return false;
  }
  const ssize_t n =
      ::sendto(fd_, data, size, MSG_DONTWAIT | MSG_NOSIGNAL, reinterpret_cast<const sockaddr*>(&addr_), addr_len_);
  if (n != static_cast<ssize_t>(size)) {
    ++failed_;
    return false;
  }
  return true;
}

bool SystemdNotifier::notify(std::string_view state) noexcept { return send(state.data(), state.size()); }

bool SystemdNotifier::ping_watchdog_if_due(std::int64_t now_ns) noexcept {
  if (watchdog_ns_ <= 0 || fd_ < 0) {
    return false;
  }
  if (pinged_ && now_ns - last_ping_ns_ < watchdog_ns_ / 2) {
    return false;
  }
  static constexpr char kPing[] = "WATCHDOG=1";
  pinged_ = true;
  last_ping_ns_ = now_ns;
  if (!send(kPing, sizeof kPing - 1)) {
    return false;
  }
  ++pings_;
  return true;
}

}  // namespace velest::platform
