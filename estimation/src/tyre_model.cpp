#include "velest/estimation/tyre_model.hpp"

namespace velest::estimation {

// Two versions on x86-64 GCC builds, chosen once by the dynamic linker (an ifunc): the release preset's
// portable code (SSE2) and x86-64-v3's, which evaluates two wheel pairs per AVX2 instruction. at<2>() and
// the pair functions are always inlined, so each clone has its own code for them. Not in sanitizer builds:
// the ifunc resolver runs during relocation, before the sanitizer's runtime, and TSan's instrumentation
// of it crashed every program at load (test_rx_loop_threads in the tsan preset).
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__SANITIZE_THREAD__) && \
    !defined(__SANITIZE_ADDRESS__)
__attribute__((target_clones("arch=x86-64-v3", "default")))
#endif
std::array<TyreBalance, 2>
TyreForces::at_two(const std::array<double, 2>& vx_m_s, const std::array<double, 2>& vy_m_s,
                   const std::array<double, 2>& r_rad_s) const noexcept {
  return at<2>(vx_m_s, vy_m_s, r_rad_s);
}

}  // namespace velest::estimation
