// RingFeed, the loop's side of the receive ring in `velest run`: messages go
// into the cycle of their grid instant, later ones wait for the next cycle,
// late arrivals and clock steps are counted, and nothing allocates.
#include "velest/app/ring_feed.hpp"

#include <gtest/gtest.h>

#include <memory>

#include "velest/app/startup.hpp"
#include "velest/platform/alloc_counter.hpp"

namespace {

namespace app = velest::app;
namespace drv = velest::drivers;
namespace est = velest::estimation;
using est::TimeNs;

constexpr TimeNs kMs = 1'000'000;

struct Fixture {
  app::AppConfig cfg = [] {
    std::vector<std::string> e;
    return app::load_app_config(app::default_car_file(), e);
  }();
  app::GruModel none;
  std::unique_ptr<app::Pipeline> pipe = std::make_unique<app::Pipeline>(cfg, none, 0, 0);
  drv::SpscRing<drv::RxSample, 64> ring;
  app::RingFeed feed{ring};

  void rx(TimeNs t) {
    drv::RxSample s;
    s.timestamp_ns = t;
    s.message = drv::Steering{.road_wheel_angle_rad = 0.01F};
    ASSERT_TRUE(ring.try_push(s));
  }
};

TEST(RingFeed, TakesWhatIsStampedUpToTheInstantAndHoldsTheRest) {
  Fixture f;
  f.rx(1 * kMs);
  f.rx(5 * kMs);
  f.rx(6 * kMs);  // arrived after the 5 ms deadline, before the loop woke
  f.rx(7 * kMs);
  velest::platform::AllocationCounter allocs;
  EXPECT_EQ(f.feed.feed_until(5 * kMs, *f.pipe), 2U);
  EXPECT_EQ(f.feed.held_back(), 1U);
  EXPECT_EQ(f.feed.feed_until(10 * kMs, *f.pipe), 2U);
  EXPECT_EQ(f.feed.feed_until(15 * kMs, *f.pipe), 0U);
  EXPECT_EQ(f.feed.late_into_ring(), 0U);
  EXPECT_EQ(allocs.count(), 0U);
}

TEST(RingFeed, CountsMessagesThatReachedTheRingAfterTheirCycle) {
  Fixture f;
  EXPECT_EQ(f.feed.feed_until(5 * kMs, *f.pipe), 0U);
  f.rx(4 * kMs);  // stamped before the 5 ms instant, but the receive thread was late
  f.rx(9 * kMs);
  EXPECT_EQ(f.feed.feed_until(10 * kMs, *f.pipe), 2U);
  EXPECT_EQ(f.feed.late_into_ring(), 1U);
}

TEST(RingFeed, AStampFarAheadIsAClockStepAndGoesInNow) {
  Fixture f;
  f.rx(5 * kMs + app::RingFeed::kMaxHoldNs + 1);
  f.rx(6 * kMs);
  EXPECT_EQ(f.feed.feed_until(5 * kMs, *f.pipe), 1U);  // the far one; the next waits
  EXPECT_EQ(f.feed.held_back(), 1U);
  EXPECT_EQ(f.feed.feed_until(10 * kMs, *f.pipe), 1U);
}

// The bus silent for longer than max_gap: the pipeline starts over before the
// first message after the silence, as `velest replay` does at a gap in a log.
TEST(RingFeed, ASilenceBeyondMaxGapResetsThePipeline) {
  Fixture f;
  app::RingFeed feed{f.ring, 2'000 * kMs};
  f.rx(1 * kMs);
  f.rx(2 * kMs);
  EXPECT_EQ(feed.feed_until(5 * kMs, *f.pipe), 2U);
  f.rx(1'900 * kMs);  // 1.9 s of silence: integrated through
  EXPECT_EQ(feed.feed_until(1'900 * kMs, *f.pipe), 1U);
  EXPECT_EQ(f.pipe->estimator().counters().resets, 0U);
  f.rx(4'000 * kMs);  // 2.1 s of silence
  velest::platform::AllocationCounter allocs;
  EXPECT_EQ(feed.feed_until(4'000 * kMs, *f.pipe), 1U);
  EXPECT_EQ(allocs.count(), 0U);
  EXPECT_EQ(feed.gaps(), 1U);
  EXPECT_EQ(f.pipe->estimator().counters().resets, 1U);
}

// Stamped beyond max_gap ahead of the cycle (before a step of the stamps'
// clock, or garbage): dropped and counted, so it cannot hold a channel.
TEST(RingFeed, AStampBeyondMaxGapAheadIsDropped) {
  Fixture f;
  app::RingFeed feed{f.ring, 2'000 * kMs};
  f.rx(3'600'000 * kMs);
  f.rx(4 * kMs);
  EXPECT_EQ(feed.feed_until(5 * kMs, *f.pipe), 1U);
  EXPECT_EQ(feed.dropped_far_ahead(), 1U);
  EXPECT_EQ(f.pipe->estimator().counters().resets, 0U);
}

// velest run (max_gap set): a loop that woke 70 ms late still puts a message
// stamped 30 ms after the instant into the cycle of its own instant, as
// velest replay of the capture does (it went in early before: future-stamped).
TEST(RingFeed, WithMaxGapAMessageWaitsForItsCycleHoweverLateTheLoop) {
  Fixture f;
  app::RingFeed feed{f.ring, 2'000 * kMs};
  f.rx(4 * kMs);
  f.rx(5 * kMs + app::RingFeed::kMaxHoldNs + 10 * kMs);
  EXPECT_EQ(feed.feed_until(5 * kMs, *f.pipe), 1U);
  EXPECT_EQ(feed.held_back(), 1U);
  EXPECT_EQ(feed.feed_until(30 * kMs, *f.pipe), 0U);
  EXPECT_EQ(feed.feed_until(35 * kMs, *f.pipe), 1U);
  EXPECT_EQ(f.pipe->estimator().zoh().stats().future_stamped, 0U);
}

TEST(RingFeed, AFullRingIsDrainedInOneCycle) {
  Fixture f;
  for (int i = 0; i < 64; ++i) {
    f.rx(1 * kMs);
  }
  EXPECT_EQ(f.feed.feed_until(5 * kMs, *f.pipe), 64U);
}

}  // namespace
