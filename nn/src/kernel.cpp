// Kernel selection: what this binary holds (VELEST_NN_KERNELS_X86 or
// VELEST_NN_KERNELS_NEON, set by nn/CMakeLists.txt with the kernel files it
// compiles), what the CPU runs (CPUID on x86-64), and the one selected.
#include <array>
#include <atomic>

#include "velest/nn/kernel.hpp"

namespace velest::nn {
namespace {

struct Available {
  std::array<Kernel, 5> list{};
  std::size_t n = 0;
};

const Available& available() noexcept {
  static const Available a = [] {
    Available r;
    r.list[r.n++] = Kernel::reference;
#if VELEST_NN_KERNELS_X86
    r.list[r.n++] = Kernel::sse2;  // the x86-64 baseline
    __builtin_cpu_init();
    const bool avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    if (avx2) {
      r.list[r.n++] = Kernel::avx2;
    }
    if (avx2 && __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
        __builtin_cpu_supports("avx512vl")) {
      r.list[r.n++] = Kernel::avx512;
    }
#endif
#if VELEST_NN_KERNELS_NEON
    r.list[r.n++] = Kernel::neon;
#endif
    return r;
  }();
  return a;
}

const detail::KernelTable& table_of(Kernel k) noexcept {
  switch (k) {
#if VELEST_NN_KERNELS_X86
    case Kernel::sse2:
      return detail::kSse2Kernel;
    case Kernel::avx2:
      return detail::kAvx2Kernel;
    case Kernel::avx512:
      return detail::kAvx512Kernel;
#endif
#if VELEST_NN_KERNELS_NEON
    case Kernel::neon:
      return detail::kNeonKernel;
#endif
    default:
      return detail::kReferenceKernel;
  }
}

std::atomic<const detail::KernelTable*>& selected() noexcept {
  static std::atomic<const detail::KernelTable*> s{&table_of(best_kernel())};
  return s;
}

constexpr std::array<Kernel, 5> kAll{Kernel::reference, Kernel::sse2, Kernel::avx2, Kernel::neon, Kernel::avx512};

}  // namespace

std::string_view kernel_name(Kernel k) noexcept {
  switch (k) {
    case Kernel::reference:
      return "reference";
    case Kernel::sse2:
      return "sse2";
    case Kernel::avx2:
      return "avx2";
    case Kernel::neon:
      return "neon";
    case Kernel::avx512:
      return "avx512";
  }
  return "?";
}

std::span<const Kernel> available_kernels() noexcept { return {available().list.data(), available().n}; }

Kernel best_kernel() noexcept {
  // avx512 is not auto's: alone its Rnn1 step takes 0.90-0.94 of avx2's time on this VM's Zen 4, but in
  // the whole cycle (bench_cycle, fused float 3.19-3.27 us against 3.08-3.17) and in the replay it is no
  // faster (nn/README.md). It stays selectable, and VELEST_DIAG_NETWORK_RUN reports it.
  const auto all = available_kernels();
  return all.back() == Kernel::avx512 ? all[all.size() - 2] : all.back();
}

KernelParse parse_kernel(std::string_view text) {
  if (text == "auto") {
    return {best_kernel(), {}};
  }
  for (const Kernel k : kAll) {
    if (text != kernel_name(k)) {
      continue;
    }
    for (const Kernel a : available_kernels()) {
      if (a == k) {
        return {k, {}};
      }
    }
    std::string have;
    for (const Kernel a : available_kernels()) {
      have += (have.empty() ? "" : ", ") + std::string{kernel_name(a)};
    }
    return {std::nullopt, "kernel \"" + std::string{text} + "\" cannot run here (" +
                              (k == Kernel::neon ? "not an ARM build" : "CPU or build lacks it") +
                              "); this binary and CPU run: auto, " + have};
  }
  return {std::nullopt,
          "unknown kernel \"" + std::string{text} + "\"; expected auto, reference, sse2, avx2, avx512 or neon"};
}

bool select_kernel(Kernel k) noexcept {
  for (const Kernel a : available_kernels()) {
    if (a == k) {
      selected().store(&table_of(k), std::memory_order_relaxed);
      return true;
    }
  }
  return false;
}

Kernel selected_kernel() noexcept { return selected().load(std::memory_order_relaxed)->id; }

namespace detail {
const KernelTable& selected_table() noexcept { return *selected().load(std::memory_order_relaxed); }
}  // namespace detail

}  // namespace velest::nn
