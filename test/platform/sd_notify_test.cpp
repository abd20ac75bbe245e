// The notification protocol against a real AF_UNIX datagram socket standing
// in for systemd (path and abstract names), the watchdog pacing, and the
// environment variables.
#include "velest/platform/sd_notify.hpp"

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <string>

#include "velest/platform/alloc_counter.hpp"

namespace vp = velest::platform;

namespace {
// A bound datagram socket: what systemd listens on.
class FakeManager {
 public:
  explicit FakeManager(const std::string& name) : name_{name} {
    fd_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::memcpy(a.sun_path, name.data(), name.size());
    socklen_t len = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + name.size() + 1);
    if (name[0] == '@') {
      a.sun_path[0] = '\0';
      len = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + name.size());
    } else {
      unlink(name.c_str());
    }
    bound_ = fd_ >= 0 && bind(fd_, reinterpret_cast<const sockaddr*>(&a), len) == 0;
  }
  ~FakeManager() {
    if (fd_ >= 0) {
      close(fd_);
    }
    if (name_[0] != '@') {
      unlink(name_.c_str());
    }
  }
  FakeManager(const FakeManager&) = delete;
  FakeManager& operator=(const FakeManager&) = delete;
  [[nodiscard]] bool bound() const { return bound_; }
  // The next datagram, "" if none is waiting.
  std::string receive() {
    char buf[256];
    const ssize_t n = recv(fd_, buf, sizeof buf, MSG_DONTWAIT);
    return n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : std::string{};
  }

 private:
  std::string name_;
  int fd_ = -1;
  bool bound_ = false;
};

std::string temp_socket_path() { return "/tmp/velest-notify-test-" + std::to_string(getpid()) + ".sock"; }
}  // namespace

TEST(SystemdNotifier, DisabledWithoutSocket) {
  vp::SystemdNotifier n;
  EXPECT_FALSE(n.enabled());
  EXPECT_FALSE(n.ready());
  EXPECT_FALSE(n.ping_watchdog_if_due(0));
  EXPECT_EQ(n.error(), "");
}

TEST(SystemdNotifier, SendsStatesToAPathSocket) {
  FakeManager manager{temp_socket_path()};
  ASSERT_TRUE(manager.bound());
  vp::SystemdNotifier n{temp_socket_path()};
  ASSERT_TRUE(n.enabled()) << n.error();
  EXPECT_TRUE(n.ready());
  EXPECT_EQ(manager.receive(), "READY=1");
  EXPECT_TRUE(n.notify("STATUS=estimating"));
  EXPECT_EQ(manager.receive(), "STATUS=estimating");
  EXPECT_TRUE(n.stopping());
  EXPECT_EQ(manager.receive(), "STOPPING=1");
  EXPECT_EQ(n.watchdog_timeout_ns(), 0);
  EXPECT_FALSE(n.ping_watchdog_if_due(0));  // no watchdog configured
}

// Pings at half the timeout; the cyclic-path call allocates nothing.
TEST(SystemdNotifier, WatchdogPingsAtHalfTheTimeoutOnAnAbstractSocket) {
  ASSERT_TRUE(vp::alloc_counter_linked());
  const std::string name = "@velest-notify-test-" + std::to_string(getpid());
  FakeManager manager{name};
  ASSERT_TRUE(manager.bound());
  vp::SystemdNotifier n{name, 2'000'000};  // WatchdogSec=2s
  ASSERT_TRUE(n.enabled()) << n.error();
  EXPECT_EQ(n.watchdog_timeout_ns(), 2'000'000'000);
  int sent = 0;
  {
    const vp::AllocationCounter allocations;
    // 200 Hz for 3.5 s: pings at 0, 1, 2, 3 s.
    for (std::int64_t k = 0; k < 700; ++k) {
      sent += n.ping_watchdog_if_due(k * 5'000'000) ? 1 : 0;
    }
    EXPECT_EQ(allocations.count(), 0u);
  }
  EXPECT_EQ(sent, 4);
  EXPECT_EQ(n.pings(), 4u);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(manager.receive(), "WATCHDOG=1");
  }
  EXPECT_EQ(manager.receive(), "");
}

TEST(SystemdNotifier, FromEnvironment) {
  FakeManager manager{temp_socket_path()};
  ASSERT_TRUE(manager.bound());
  setenv("NOTIFY_SOCKET", temp_socket_path().c_str(), 1);
  setenv("WATCHDOG_USEC", "500000", 1);
  setenv("WATCHDOG_PID", std::to_string(getpid()).c_str(), 1);
  {
    vp::SystemdNotifier n = vp::SystemdNotifier::from_environment();
    ASSERT_TRUE(n.enabled());
    EXPECT_EQ(n.watchdog_timeout_ns(), 500'000'000);
    EXPECT_TRUE(n.ping_watchdog_if_due(123));
    EXPECT_EQ(manager.receive(), "WATCHDOG=1");
  }
  setenv("WATCHDOG_PID", std::to_string(getpid() + 1).c_str(), 1);  // another process's watchdog
  EXPECT_EQ(vp::SystemdNotifier::from_environment().watchdog_timeout_ns(), 0);
  setenv("WATCHDOG_USEC", "garbage", 1);
  unsetenv("WATCHDOG_PID");
  EXPECT_EQ(vp::SystemdNotifier::from_environment().watchdog_timeout_ns(), 0);
  unsetenv("NOTIFY_SOCKET");
  unsetenv("WATCHDOG_USEC");
  EXPECT_FALSE(vp::SystemdNotifier::from_environment().enabled());
}

TEST(SystemdNotifier, BadSocketNamesAreClearErrors) {
  vp::SystemdNotifier relative{"run/notify"};
  EXPECT_FALSE(relative.enabled());
  EXPECT_NE(relative.error().find("neither an absolute path nor '@name'"), std::string::npos) << relative.error();
  vp::SystemdNotifier too_long{"/" + std::string(200, 'x')};
  EXPECT_FALSE(too_long.enabled());
  EXPECT_NE(too_long.error().find("longer than 107 bytes"), std::string::npos) << too_long.error();
}

TEST(SystemdNotifier, MissingManagerCountsFailedSends) {
  vp::SystemdNotifier n{"/tmp/velest-notify-nobody-" + std::to_string(getpid()), 1'000'000};
  ASSERT_TRUE(n.enabled());
  EXPECT_FALSE(n.ready());
  EXPECT_FALSE(n.ping_watchdog_if_due(0));
  EXPECT_EQ(n.failed_sends(), 2u);
  EXPECT_EQ(n.pings(), 0u);
}
