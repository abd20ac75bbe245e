#pragma once
/// @file
/// Single-producer single-consumer lock-free ring buffer.
///
///     SpscRing<RxSample, 1024> ring;          // the owner declares capacity and storage
///     SpscRingRef<RxSample>& r = ring;         // code that only pushes/pops takes any capacity
///     r.try_push(sample);                      // producer thread only; false (and counted) when full
///     r.try_pop(out);                          // consumer thread only; false when empty
///
/// Concurrency contract: exactly one thread calls try_push() and exactly one
/// (possibly other) thread calls try_pop() at a time. Neither ever blocks,
/// spins or allocates. The producer publishes a slot with a release store of
/// its index and the consumer acquires it (and vice versa for freeing a slot),
/// so the element is fully written before the other side can see it.
/// size() and empty() are snapshots: from the producer's side the ring may be
/// emptier than reported, from the consumer's side fuller.
/// The producer's and the consumer's indices live on separate cache lines, each
/// with that side's cached copy of the other's index, so in steady state each
/// side touches the other's line only when its cached copy says full/empty.

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "velest/platform/realtime.hpp"

namespace velest::drivers {

/// Cache-line size assumed for separating the indices (x86-64, Cortex-A).
inline constexpr std::size_t kCacheLine = 64;

/// The ring's algorithm over storage it does not own: the size-erased interface.
template <class T>
class SpscRingRef {
  static_assert(std::is_nothrow_copy_assignable_v<T>, "elements are copied in the real-time path");

 public:
  SpscRingRef(const SpscRingRef&) = delete;
  SpscRingRef& operator=(const SpscRingRef&) = delete;

  /// Producer only. Copies `v` in; false when the ring is full (the push is dropped and counted).
  VELEST_RT bool try_push(const T& v) noexcept {
    const std::size_t h = prod_.head.load(std::memory_order_relaxed);
    if (h - prod_.cached_tail >= capacity_) {
      prod_.cached_tail = cons_.tail.load(std::memory_order_acquire);
      if (h - prod_.cached_tail >= capacity_) {
        // only the producer writes this counter: a relaxed load + store, no read-modify-write
        overflows_.store(overflows_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
        return false;
      }
    }
    storage_[h & mask_] = v;
    prod_.head.store(h + 1, std::memory_order_release);
    return true;
  }

  /// Consumer only. Moves the oldest element to `out`; false when the ring is empty.
  VELEST_RT bool try_pop(T& out) noexcept {
    const std::size_t t = cons_.tail.load(std::memory_order_relaxed);
    if (t == cons_.cached_head) {
      cons_.cached_head = prod_.head.load(std::memory_order_acquire);
      if (t == cons_.cached_head) {
        return false;
      }
    }
    out = storage_[t & mask_];
    cons_.tail.store(t + 1, std::memory_order_release);
    return true;
  }

  /// Elements in the ring (a snapshot; see the contract above).
  [[nodiscard]] std::size_t size() const noexcept {
    const std::size_t t = cons_.tail.load(std::memory_order_acquire);
    const std::size_t h = prod_.head.load(std::memory_order_acquire);
    return h >= t ? h - t : 0;
  }
  [[nodiscard]] bool empty() const noexcept { return size() == 0; }
  [[nodiscard]] std::size_t capacity() const noexcept { return capacity_; }
  /// Pushes dropped because the ring was full, since construction. Any thread may read it.
  [[nodiscard]] std::uint64_t overflows() const noexcept { return overflows_.load(std::memory_order_relaxed); }
  /// Pushes accepted since construction (a snapshot).
  [[nodiscard]] std::uint64_t pushed() const noexcept { return prod_.head.load(std::memory_order_relaxed); }

 protected:
  SpscRingRef(T* storage, std::size_t capacity) noexcept
      : storage_{storage}, capacity_{capacity}, mask_{capacity - 1} {}
  ~SpscRingRef() = default;

 private:
  struct alignas(kCacheLine) Producer {
    std::atomic<std::size_t> head{0};  ///< next slot to write; written by the producer only
    std::size_t cached_tail{0};        ///< producer's last view of the consumer's tail
  };
  struct alignas(kCacheLine) Consumer {
    std::atomic<std::size_t> tail{0};  ///< next slot to read; written by the consumer only
    std::size_t cached_head{0};        ///< consumer's last view of the producer's head
  };
  Producer prod_;
  Consumer cons_;
  alignas(kCacheLine) std::atomic<std::uint64_t> overflows_{0};
  T* storage_;
  std::size_t capacity_;
  std::size_t mask_;
};

namespace detail {
/// The slots, a base listed before SpscRingRef so that they exist when it is constructed.
template <class T, std::size_t Capacity>
struct RingSlots {
  alignas(kCacheLine) std::array<T, Capacity> slots{};
};
}  // namespace detail

/// A ring of `Capacity` elements (a power of two), storage inside the object.
template <class T, std::size_t Capacity>
class SpscRing final : private detail::RingSlots<T, Capacity>, public SpscRingRef<T> {
  static_assert(Capacity >= 2 && (Capacity & (Capacity - 1)) == 0, "capacity must be a power of two >= 2");
  static_assert(Capacity <= (std::size_t{1} << 24), "keep rings small enough to live inside their owner");
  static_assert(std::atomic<std::size_t>::is_always_lock_free, "the ring needs lock-free indices");

 public:
  SpscRing() noexcept : SpscRingRef<T>{this->slots.data(), Capacity} {}
  ~SpscRing() = default;
  SpscRing(const SpscRing&) = delete;
  SpscRing& operator=(const SpscRing&) = delete;

  static constexpr std::size_t kCapacity = Capacity;
};

}  // namespace velest::drivers
