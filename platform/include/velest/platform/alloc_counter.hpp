#pragma once
/// @file
/// Counts heap allocations made by the calling thread. The counting global
/// `operator new`/`delete` replacements live in the `velest_alloc_counter`
/// library: link it into a test (or an application built with
/// VELEST_ALLOC_GUARD) to make the counts real. Without it, `linked()` is false
/// and counts stay zero, so a test must assert `linked()` first.

#include <cstdint>

namespace velest::platform {

/// Number of allocations made by this thread since it started: operator new
/// (any form) and, where alloc_counter_counts_malloc(), the C allocator
/// (malloc, calloc, realloc, posix_memalign, aligned_alloc, memalign, valloc).
[[nodiscard]] std::uint64_t thread_allocations() noexcept;

/// True when the counting allocator is linked into this program.
[[nodiscard]] bool alloc_counter_linked() noexcept;

/// True when malloc and friends are counted too (glibc builds without
/// Address/ThreadSanitizer, which own malloc themselves).
[[nodiscard]] bool alloc_counter_counts_malloc() noexcept;

/// Scope guard: allocations made by this thread during its lifetime.
class AllocationCounter {
 public:
  AllocationCounter() noexcept : start_{thread_allocations()} {}
  [[nodiscard]] std::uint64_t count() const noexcept { return thread_allocations() - start_; }

 private:
  std::uint64_t start_;
};

}  // namespace velest::platform
