#pragma once
// The x86 fixed-point kernels' integer operations (kernel_fixed_body.hpp's
// `O`) on GCC vectors of 16 (sse2) or 32 bytes (avx2); the kernel file's
// `Derived` adds what differs: pmaddwd (its builtin per width), gather,
// store16, hsumi. Included inside the kernel file's anonymous namespace, after
// `usize`; every vector it loads or stores is aligned to its width, or to 32
// bytes where it is wider (avx512).

// (The vector types come in as parameters: GCC has no dependent vector_size.)
template <class VInt32, class VInt16, class VHalf16, class Derived>
struct X86Int {
  using VI = VInt32;   ///< kL int32
  using VS = VInt16;   ///< 2 kL int16
  using VH = VHalf16;  ///< kL int16
  static constexpr usize Bytes = sizeof(VI);
  static constexpr usize kL = Bytes / 4;
  static constexpr usize kAlign = Bytes < 32 ? Bytes : 32;  ///< what kernel.hpp promises: 32-byte arrays
  static VI spliti(std::int32_t s) noexcept { return VI{} + s; }
  static VI loadi(const std::int32_t* p) noexcept {
    VI v;
    __builtin_memcpy(&v, __builtin_assume_aligned(p, kAlign), sizeof v);
    return v;
  }
  static void storei(std::int32_t* p, VI v) noexcept {
    __builtin_memcpy(__builtin_assume_aligned(p, kAlign), &v, sizeof v);
  }
  static VS loads(const std::int16_t* p) noexcept {
    VS v;
    __builtin_memcpy(&v, __builtin_assume_aligned(p, kAlign), sizeof v);
    return v;
  }
  static VS pair(const std::int16_t* a) noexcept {
    std::int32_t p = 0;
    __builtin_memcpy(&p, a, sizeof p);
    return __builtin_bit_cast(VS, spliti(p));
  }
  using VA = VI;
  static VA acc_init(std::int32_t half) noexcept { return spliti(half); }
  static VI acc_finish(VA acc) noexcept { return acc; }
  static VI maddi(VI acc, VS w, VS p) noexcept { return acc + Derived::pmaddwd(w, p); }
  static VA madd(VA acc, VS w, VS p) noexcept { return maddi(acc, w, p); }
  /// a * b for b in 0..32767 and a's low 16 bits the signed factor: pmaddwd against b's zero high half.
  static VI mul_lo16(VI a, VI b) noexcept {
    return Derived::pmaddwd(__builtin_bit_cast(VS, a), __builtin_bit_cast(VS, b));
  }
  static VI load16(const std::int16_t* p) noexcept {
    VH s;
    __builtin_memcpy(&s, p, sizeof s);
    return __builtin_convertvector(s, VI);
  }
};
