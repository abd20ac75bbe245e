// Graceful stop: SIGINT/SIGTERM set the flag; a signal interrupts the loop's
// sleep and the loop returns at once; the second signal is left to the default
// action.
#include "velest/platform/signals.hpp"

#include <gtest/gtest.h>
#include <pthread.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <thread>

#include "velest/platform/clock.hpp"
#include "velest/platform/loop.hpp"
#include "velest/platform/periodic.hpp"
#include "velest/platform/telemetry.hpp"

namespace vp = velest::platform;

TEST(StopFlag, ProgramRequestAndReset) {
  vp::StopFlag f;
  EXPECT_FALSE(f.stop_requested());
  EXPECT_EQ(f.reason(), -1);
  f.request_stop();
  EXPECT_TRUE(f.stop_requested());
  EXPECT_EQ(f.reason(), 0);
  f.reset();
  EXPECT_FALSE(f.stop_requested());
}

TEST(StopSignals, SigtermAndSigintSetTheFlag) {
  vp::StopFlag f;
  ASSERT_EQ(vp::install_stop_handlers(f), "");
  std::raise(SIGTERM);
  EXPECT_TRUE(f.stop_requested());
  EXPECT_EQ(f.reason(), SIGTERM);
  f.reset();
  std::raise(SIGINT);
  EXPECT_EQ(f.reason(), SIGINT);
  f.reset();
  vp::remove_stop_handlers();
}

TEST(StopSignals, ProcessFlagIsTheDefault) {
  vp::process_stop_flag().reset();
  ASSERT_EQ(vp::install_stop_handlers(), "");
  std::raise(SIGINT);
  EXPECT_EQ(vp::process_stop_flag().reason(), SIGINT);
  vp::process_stop_flag().reset();
  vp::remove_stop_handlers();
}

// The second signal while a stop is pending takes the default action: the
// process dies of it.
TEST(StopSignalsDeathTest, SecondSignalTerminates) {
  EXPECT_EXIT(
      {
        vp::StopFlag f;
        if (!vp::install_stop_handlers(f).empty()) {
          std::_Exit(3);
        }
        std::raise(SIGTERM);  // first: sets the flag
        std::raise(SIGTERM);  // second: default action
        std::_Exit(0);
      },
      ::testing::KilledBySignal(SIGTERM), "");
}

// A loop thread sleeping with a 10 s period is woken by a signal aimed at it
// and returns kStopRequested without waiting for its deadline.
TEST(StopSignals, SignalInterruptsTheLoopSleep) {
  vp::StopFlag f;
  ASSERT_EQ(vp::install_stop_handlers(f), "");
  std::atomic<bool> running{false};
  std::atomic<int> exit_code{-1};
  std::thread loop([&] {
    vp::MonotonicClock clock;
    vp::PeriodicTimer timer{clock, vp::PeriodicConfig{vp::Period::from_ns(10'000'000'000), 0}};
    vp::TimingTelemetry tel{10'000'000'000};
    timer.start();
    running.store(true);
    exit_code.store(static_cast<int>(vp::run_periodic(timer, f, tel, [](const vp::Tick&) noexcept { return true; })));
  });
  while (!running.load()) {
    std::this_thread::yield();
  }
  // The signal may land before the thread is asleep (then the loop may go
  // to sleep with the flag already set): clear the flag and signal again until
  // the loop is gone. Each signal is then a first one, so none kills the test.
  const pthread_t handle = loop.native_handle();
  for (int i = 0; i < 2000 && exit_code.load() < 0; ++i) {
    f.reset();
    pthread_kill(handle, SIGINT);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  loop.join();
  vp::remove_stop_handlers();
  EXPECT_EQ(exit_code.load(), static_cast<int>(vp::LoopExit::kStopRequested));
}
