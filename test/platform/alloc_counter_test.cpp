#include "velest/platform/alloc_counter.hpp"

#include <gtest/gtest.h>

#include <memory>
#include <thread>
#include <vector>

using velest::platform::AllocationCounter;

TEST(AllocCounter, IsLinked) { EXPECT_TRUE(velest::platform::alloc_counter_linked()); }

TEST(AllocCounter, CountsEveryFormOfNew) {
  AllocationCounter c;
  auto a = std::make_unique<int>(1);
  auto b = std::make_unique<int[]>(4);
  std::vector<double> v(10);
  struct alignas(64) Wide {
    char x[64];
  };
  auto w = std::make_unique<Wide>();
  EXPECT_EQ(c.count(), 4u);
}

TEST(AllocCounter, NothingCountedWithoutAllocation) {
  AllocationCounter c;
  int x = 0;
  for (int i = 0; i < 100; ++i) {
    x += i;
  }
  EXPECT_EQ(x, 4950);
  EXPECT_EQ(c.count(), 0u);
}

TEST(AllocCounter, CountsPerThread) {
  AllocationCounter c;
  std::thread t([] { auto p = std::make_unique<int>(3); });  // the thread's own allocations
  t.join();
  // std::thread's start-up state is allocated by this thread; the lambda's are not.
  EXPECT_EQ(c.count(), 1u);
}
