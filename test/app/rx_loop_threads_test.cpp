// The receive thread and the real-time loop of `velest run` on two threads
// (label threads: the tsan preset runs it under ThreadSanitizer). The
// receive side is the drivers' ReplaySource: the RxPipeline that CanReceiver
// runs (decode, stamp, push into the SPSC ring), fed from the sample drive's
// log instead of a socket (SocketCAN itself runs in the vcan tests, in
// user-mode-linux, where TSan cannot start). The receive thread runs up to
// 50 ms ahead of the loop, so the ring always holds frames stamped after the
// cycle's instant; RingFeed must leave them for their own cycle, and the
// estimates must then be bit-identical to a single-threaded replay.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "test_paths.hpp"
#include "velest/app/ring_feed.hpp"
#include "velest/app/startup.hpp"
#include "velest/drivers/candump.hpp"

namespace {

namespace app = velest::app;
namespace drv = velest::drivers;
namespace est = velest::estimation;
using est::TimeNs;

std::string sample_log() { return velest::test::source_path("test/data/sim/sample.log"); }

app::AppConfig config() {
  std::vector<std::string> e;
  return app::load_app_config(app::default_car_file(), e);
}

constexpr std::size_t kCycles = 2000;  // 10 s of the drive
constexpr TimeNs kAheadNs = 10 * est::kGridPeriodNs;

TEST(RxLoopThreads, ReceiveThreadAndLoopReproduceTheSingleThreadedReplay) {
  const app::AppConfig cfg = config();
  app::GruModel none;

  // Single-threaded reference: frames straight into the pipeline.
  std::vector<drv::CandumpRecord> frames;
  {
    drv::CandumpReader r;
    ASSERT_TRUE(r.open(sample_log().c_str()));
    drv::CandumpRecord rec{};
    while (r.next(rec)) {
      frames.push_back(rec);
    }
  }
  const TimeNs first = frames.front().timestamp_ns;
  const TimeNs t0 = (first / est::kGridPeriodNs + 1) * est::kGridPeriodNs;
  std::vector<app::Estimate> want;
  {
    auto pipe = std::make_unique<app::Pipeline>(cfg, none, 0, 0);
    std::array<drv::CanFrame, app::kMaxCycleFrames> out{};
    std::size_t next = 0;
    for (std::size_t k = 0; k < kCycles; ++k) {
      const TimeNs t = t0 + static_cast<TimeNs>(k) * est::kGridPeriodNs;
      for (; next < frames.size() && frames[next].timestamp_ns <= t; ++next) {
        pipe->on_frame(frames[next].frame, frames[next].timestamp_ns);
      }
      (void)pipe->cycle(t, out);
      want.push_back(pipe->estimator().estimate());
    }
  }

  // Two threads.
  static drv::SpscRing<drv::RxSample, 4096> ring;
  drv::ReplaySource source{ring};
  ASSERT_TRUE(source.open(sample_log().c_str(), nullptr));
  std::atomic<TimeNs> loop_at{t0};          // the loop's current instant (written by the loop)
  std::atomic<TimeNs> received_to{t0 - 1};  // everything stamped up to here is in the ring
  std::atomic<bool> stop{false};
  std::thread rx{[&] {
    TimeNs to = t0;
    while (!stop.load(std::memory_order_acquire)) {
      const TimeNs limit = loop_at.load(std::memory_order_acquire) + kAheadNs;
      if (to > limit) {
        std::this_thread::yield();
        continue;
      }
      (void)source.pump_until(to - first);  // log time from its first frame
      received_to.store(to, std::memory_order_release);
      to += est::kGridPeriodNs / 2;
    }
  }};

  auto pipe = std::make_unique<app::Pipeline>(cfg, none, 0, 0);
  app::RingFeed feed{ring};
  std::array<drv::CanFrame, app::kMaxCycleFrames> out{};
  std::vector<app::Estimate> got;
  for (std::size_t k = 0; k < kCycles; ++k) {
    const TimeNs t = t0 + static_cast<TimeNs>(k) * est::kGridPeriodNs;
    loop_at.store(t, std::memory_order_release);
    while (received_to.load(std::memory_order_acquire) < t) {
      std::this_thread::yield();
    }
    (void)feed.feed_until(t, *pipe);
    (void)pipe->cycle(t, out);
    got.push_back(pipe->estimator().estimate());
  }
  stop.store(true, std::memory_order_release);
  rx.join();

  EXPECT_GT(feed.held_back(), kCycles / 2);  // the ring did hold frames of later cycles
  EXPECT_EQ(feed.late_into_ring(), 0U);
  EXPECT_EQ(source.counters().decode_errors, 0U);
  EXPECT_EQ(ring.overflows(), 0U);
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t k = 0; k < got.size(); ++k) {
    for (std::size_t o = 0; o < got[k].value.size(); ++o) {
      ASSERT_EQ(got[k].value[o], want[k].value[o]) << "cycle " << k << " output " << o;
    }
  }
}

}  // namespace
