// Counting replacements of the global allocation functions. Every form of
// operator new funnels into count_and_allocate(); deletes are not counted (a
// real-time path that frees memory it did not allocate is caught by the
// allocation count of whoever allocated it).
#include <cstddef>
#include <cstdlib>
#include <new>

#include "velest/platform/alloc_counter.hpp"

namespace {
thread_local std::uint64_t t_allocations = 0;

void* count_and_allocate(std::size_t size, std::size_t alignment) {
  ++t_allocations;
  if (size == 0) {
    size = 1;
  }
  void* p = nullptr;
  if (alignment <= alignof(std::max_align_t)) {
    p = std::malloc(size);
  } else if (posix_memalign(&p, alignment, size) != 0) {
    p = nullptr;
  }
  if (p == nullptr) {
    throw std::bad_alloc{};
  }
  return p;
}
}  // namespace

namespace velest::platform {
std::uint64_t thread_allocations() noexcept { return t_allocations; }
bool alloc_counter_linked() noexcept { return true; }
}  // namespace velest::platform

void* operator new(std::size_t size) { return count_and_allocate(size, alignof(std::max_align_t)); }
void* operator new[](std::size_t size) { return count_and_allocate(size, alignof(std::max_align_t)); }
void* operator new(std::size_t size, std::align_val_t al) {
  return count_and_allocate(size, static_cast<std::size_t>(al));
}
void* operator new[](std::size_t size, std::align_val_t al) {
  return count_and_allocate(size, static_cast<std::size_t>(al));
}
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  try {
    return count_and_allocate(size, alignof(std::max_align_t));
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  try {
    return count_and_allocate(size, alignof(std::max_align_t));
  } catch (...) {
    return nullptr;
  }
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
