#pragma once
/// @file
/// Counts heap allocations made by the calling thread. The counting global
/// `operator new`/`delete` replacements live in the `velest_alloc_counter`
/// library: link it into a test (or an application built with
/// VELEST_ALLOC_GUARD) to make the counts real. Without it, `linked()` is false
/// and counts stay zero, so a test must assert `linked()` first.

#include <cstdint>

namespace velest::platform {

/// Number of allocations (operator new, any form, and malloc-family calls
/// routed through it) made by this thread since it started.
[[nodiscard]] std::uint64_t thread_allocations() noexcept;

/// True when the counting allocator is linked into this program.
[[nodiscard]] bool alloc_counter_linked() noexcept;

/// Scope guard: allocations made by this thread during its lifetime.
class AllocationCounter {
 public:
  AllocationCounter() noexcept : start_{thread_allocations()} {}
  [[nodiscard]] std::uint64_t count() const noexcept { return thread_allocations() - start_; }

 private:
  std::uint64_t start_;
};

}  // namespace velest::platform
