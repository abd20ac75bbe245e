#include "velest/platform/alloc_counter.hpp"

#include <gtest/gtest.h>

#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <cstring>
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

namespace {
void* volatile g_sink = nullptr;  // keeps the compiler from eliding allocation/free pairs
}

TEST(AllocCounter, CountsPerThread) {
  std::uint64_t in_child = 0;
  std::thread t([&] {
    const AllocationCounter mine;
    auto p = std::make_unique<int>(3);
    g_sink = p.get();
    in_child = mine.count();
  });
  const AllocationCounter parent;  // after the thread's creation, which allocates its start-up state here
  t.join();
  const std::uint64_t in_parent = parent.count();  // before any failure message allocates
  EXPECT_EQ(in_child, 1u);
  EXPECT_EQ(in_parent, 0u);  // the child's allocation is not this thread's
}

TEST(AllocCounter, CountsTheCAllocator) {
  if (!velest::platform::alloc_counter_counts_malloc()) {
    GTEST_SKIP() << "sanitizer build: malloc belongs to the sanitizer, only operator new is counted";
  }
  const AllocationCounter c;
  void* p = std::malloc(16);
  g_sink = p;
  void* q = std::calloc(2, 8);
  g_sink = q;
  p = std::realloc(p, 4096);
  g_sink = p;
  void* a = aligned_alloc(64, 128);
  g_sink = a;
  void* m = nullptr;
  ASSERT_EQ(posix_memalign(&m, 64, 64), 0);
  g_sink = m;
  char* d = strdup("strdup allocates through malloc");
  g_sink = d;
  EXPECT_EQ(c.count(), 6u);
  std::free(p);
  std::free(q);
  std::free(a);
  std::free(m);
  std::free(d);
  EXPECT_EQ(c.count(), 6u);  // frees are not counted
  void* bad = nullptr;
  EXPECT_EQ(posix_memalign(&bad, 3, 64), EINVAL);
}
