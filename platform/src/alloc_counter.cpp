// Counting replacements of the global allocation functions. Every form of
// operator new is counted; so is the C allocator (malloc, calloc, realloc,
// posix_memalign, aligned_alloc, memalign, valloc, pvalloc), which this object
// replaces with counting wrappers around glibc's __libc_* entry points, so a
// cyclic function that reaches malloc() through C code (printf, strdup, a
// library) is caught too. Under AddressSanitizer/ThreadSanitizer, which
// intercept malloc themselves, only operator new is counted
// (alloc_counter_counts_malloc() says which). Deletes and free() are not
// counted (a real-time path that frees memory it did not allocate is caught
// by the allocation count of whoever allocated it).
#include <cerrno>
#include <cstddef>
#include <cstdlib>
#include <new>

#include "velest/platform/alloc_counter.hpp"

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define VELEST_COUNT_MALLOC 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
#define VELEST_COUNT_MALLOC 0
#endif
#endif
#if !defined(VELEST_COUNT_MALLOC) && defined(__GLIBC__)
#define VELEST_COUNT_MALLOC 1
#elif !defined(VELEST_COUNT_MALLOC)
#define VELEST_COUNT_MALLOC 0
#endif

#if VELEST_COUNT_MALLOC
// glibc's allocator under its internal names (exported since glibc 2.0).
extern "C" {
void* __libc_malloc(std::size_t size);                           // NOLINT(bugprone-reserved-identifier)
void* __libc_calloc(std::size_t n, std::size_t size);            // NOLINT(bugprone-reserved-identifier)
void* __libc_realloc(void* p, std::size_t size);                 // NOLINT(bugprone-reserved-identifier)
void* __libc_memalign(std::size_t alignment, std::size_t size);  // NOLINT(bugprone-reserved-identifier)
void* __libc_valloc(std::size_t size);                           // NOLINT(bugprone-reserved-identifier)
void* __libc_pvalloc(std::size_t size);                          // NOLINT(bugprone-reserved-identifier)
}
#endif

namespace {
thread_local std::uint64_t t_allocations = 0;

void* raw_allocate(std::size_t size, std::size_t alignment) noexcept {
#if VELEST_COUNT_MALLOC
  return alignment <= alignof(std::max_align_t) ? __libc_malloc(size) : __libc_memalign(alignment, size);
#else
  void* p = nullptr;
  if (alignment <= alignof(std::max_align_t)) {
    return std::malloc(size);
  }
  return posix_memalign(&p, alignment, size) == 0 ? p : nullptr;
#endif
}

void* count_and_allocate(std::size_t size, std::size_t alignment) {
  ++t_allocations;
  if (size == 0) {
    size = 1;
  }
  void* p = raw_allocate(size, alignment);
  if (p == nullptr) {
    throw std::bad_alloc{};
  }
  return p;
}

#if VELEST_COUNT_MALLOC
bool valid_alignment(std::size_t a) noexcept { return a != 0 && (a & (a - 1)) == 0 && a % sizeof(void*) == 0; }
#endif
}  // namespace

namespace velest::platform {
std::uint64_t thread_allocations() noexcept { return t_allocations; }
bool alloc_counter_linked() noexcept { return true; }
bool alloc_counter_counts_malloc() noexcept { return VELEST_COUNT_MALLOC != 0; }
}  // namespace velest::platform

#if VELEST_COUNT_MALLOC
extern "C" {
void* malloc(std::size_t size) {
  ++t_allocations;
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  ++t_allocations;
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  if (size != 0) {
    ++t_allocations;  // may move the block: an allocation for the real-time rules
  }
  return __libc_realloc(p, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) {
  if (!valid_alignment(alignment)) {
    return EINVAL;
  }
  ++t_allocations;
  void* p = __libc_memalign(alignment, size);
  if (p == nullptr) {
    return ENOMEM;
  }
  *out = p;
  return 0;
}
void* aligned_alloc(std::size_t alignment, std::size_t size) {
  ++t_allocations;
  return __libc_memalign(alignment, size);
}
void* memalign(std::size_t alignment, std::size_t size) {
  ++t_allocations;
  return __libc_memalign(alignment, size);
}
void* valloc(std::size_t size) {
  ++t_allocations;
  return __libc_valloc(size);
}
void* pvalloc(std::size_t size) {
  ++t_allocations;
  return __libc_pvalloc(size);
}
}
#endif

void* operator new(std::size_t size) { return count_and_allocate(size, alignof(std::max_align_t)); }
void* operator new[](std::size_t size) { return count_and_allocate(size, alignof(std::max_align_t)); }
void* operator new(std::size_t size, std::align_val_t al) {
  return count_and_allocate(size, static_cast<std::size_t>(al));
}
void* operator new[](std::size_t size, std::align_val_t al) {
  return count_and_allocate(size, static_cast<std::size_t>(al));
}
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  ++t_allocations;
  return raw_allocate(size == 0 ? 1 : size, alignof(std::max_align_t));
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  ++t_allocations;
  return raw_allocate(size == 0 ? 1 : size, alignof(std::max_align_t));
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
