#include "velest/platform/alloc_counter.hpp"

// Defaults used when velest_alloc_counter is not linked: nothing is counted.
namespace velest::platform {
[[gnu::weak]] std::uint64_t thread_allocations() noexcept { return 0; }
[[gnu::weak]] bool alloc_counter_linked() noexcept { return false; }
[[gnu::weak]] bool alloc_counter_counts_malloc() noexcept { return false; }
}  // namespace velest::platform
