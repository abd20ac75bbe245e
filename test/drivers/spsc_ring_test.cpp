// SPSC ring: FIFO order, capacity and overflow counting, wrap-around, the
// size-erased interface, zero allocations, and a two-thread stream checked for
// order and completeness (run under ThreadSanitizer by the tsan preset).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <thread>

#include "velest/drivers/can_frame.hpp"
#include "velest/drivers/spsc_ring.hpp"
#include "velest/platform/alloc_counter.hpp"

using velest::drivers::CanFrame;
using velest::drivers::SpscRing;
using velest::drivers::SpscRingRef;

TEST(SpscRing, FifoCapacityAndOverflow) {
  SpscRing<int, 8> ring;
  EXPECT_EQ(ring.capacity(), 8U);
  EXPECT_TRUE(ring.empty());
  int out = -1;
  EXPECT_FALSE(ring.try_pop(out));
  for (int i = 0; i < 8; ++i) {
    EXPECT_TRUE(ring.try_push(i));
  }
  EXPECT_EQ(ring.size(), 8U);
  EXPECT_FALSE(ring.try_push(99));
  EXPECT_FALSE(ring.try_push(100));
  EXPECT_EQ(ring.overflows(), 2U);
  for (int i = 0; i < 8; ++i) {
    ASSERT_TRUE(ring.try_pop(out));
    EXPECT_EQ(out, i);
  }
  EXPECT_FALSE(ring.try_pop(out));
  EXPECT_EQ(ring.pushed(), 8U);
}

TEST(SpscRing, WrapsAroundManyTimes) {
  SpscRing<std::uint32_t, 4> ring;
  std::uint32_t next_in = 0;
  std::uint32_t next_out = 0;
  for (int round = 0; round < 1000; ++round) {
    const int n = 1 + round % 4;
    for (int k = 0; k < n; ++k) {
      ASSERT_TRUE(ring.try_push(next_in++));
    }
    std::uint32_t v = 0;
    for (int k = 0; k < n; ++k) {
      ASSERT_TRUE(ring.try_pop(v));
      ASSERT_EQ(v, next_out++);
    }
  }
  EXPECT_EQ(ring.overflows(), 0U);
  EXPECT_TRUE(ring.empty());
}

namespace {
// Code that takes any capacity through the size-erased interface.
int drain(SpscRingRef<int>& r) {
  int sum = 0;
  int v = 0;
  while (r.try_pop(v)) {
    sum += v;
  }
  return sum;
}
}  // namespace

TEST(SpscRing, SizeErasedInterface) {
  SpscRing<int, 16> a;
  SpscRing<int, 256> b;
  for (int i = 1; i <= 10; ++i) {
    a.try_push(i);
    b.try_push(2 * i);
  }
  EXPECT_EQ(drain(a), 55);
  EXPECT_EQ(drain(b), 110);
  static_assert(sizeof(SpscRing<CanFrame, 64>) >= 64 * sizeof(CanFrame), "storage inside the object");
}

TEST(SpscRing, NoAllocation) {
  ASSERT_TRUE(velest::platform::alloc_counter_linked());
  auto* ring = new SpscRing<CanFrame, 64>();  // construction may allocate; pushing and popping must not
  velest::platform::AllocationCounter c;
  CanFrame f{};
  for (std::uint32_t i = 0; i < 10000; ++i) {
    f.id = i;
    ring->try_push(f);
    if (i % 3 != 0) {
      ring->try_pop(f);
    }
  }
  EXPECT_EQ(c.count(), 0U);
  EXPECT_GT(ring->overflows(), 0U);
  delete ring;
}

// One producer, one consumer on two threads: every accepted element arrives
// exactly once and in order; every rejected push is counted.
TEST(SpscRingThreads, StreamKeepsOrderAndCountsDrops) {
  constexpr std::uint64_t kItems = 50'000;
  SpscRing<std::uint64_t, 256> ring;
  std::atomic<bool> done{false};
  std::uint64_t accepted = 0;
  std::uint64_t rejected = 0;
  std::thread producer([&] {
    for (std::uint64_t i = 0; i < kItems; ++i) {
      // retry a few times, then drop (the RX thread's policy is to drop and count)
      bool ok = false;
      for (int attempt = 0; attempt < 4 && !ok; ++attempt) {
        ok = ring.try_push(i);
        if (!ok) {
          ++rejected;
          std::this_thread::yield();
        }
      }
      accepted += ok ? 1U : 0U;
    }
    done.store(true, std::memory_order_release);
  });
  std::uint64_t received = 0;
  std::uint64_t last = 0;
  bool first = true;
  bool ordered = true;
  std::uint64_t v = 0;
  for (;;) {
    if (ring.try_pop(v)) {
      if (!first && v <= last) {
        ordered = false;
      }
      first = false;
      last = v;
      ++received;
    } else if (!done.load(std::memory_order_acquire)) {
      std::this_thread::yield();
    } else {
      while (ring.try_pop(v)) {  // whatever was pushed before `done`
        ordered = ordered && v > last;
        last = v;
        ++received;
      }
      break;
    }
  }
  producer.join();
  EXPECT_TRUE(ordered);
  EXPECT_EQ(received, accepted);
  EXPECT_EQ(ring.overflows(), rejected);
  EXPECT_EQ(ring.pushed(), accepted);
  EXPECT_GT(received, 0U);
}

// Large elements (a torn copy would be visible): the consumer checks each one's internal consistency.
TEST(SpscRingThreads, ElementsArriveWhole) {
  struct Big {
    std::uint64_t seq;
    std::array<std::uint64_t, 15> copy;
  };
  static SpscRing<Big, 64> ring;
  constexpr std::uint64_t kItems = 50'000;
  std::thread producer([&] {
    Big b{};
    for (std::uint64_t i = 0; i < kItems; ++i) {
      b.seq = i;
      b.copy.fill(i * 7 + 1);
      while (!ring.try_push(b)) {
        std::this_thread::yield();
      }
    }
  });
  Big got{};
  std::uint64_t expect = 0;
  bool whole = true;
  while (expect < kItems) {
    if (ring.try_pop(got)) {
      for (const std::uint64_t c : got.copy) {
        whole = whole && c == got.seq * 7 + 1;
      }
      whole = whole && got.seq == expect;
      ++expect;
    } else {
      std::this_thread::yield();
    }
  }
  producer.join();
  EXPECT_TRUE(whole);
}
