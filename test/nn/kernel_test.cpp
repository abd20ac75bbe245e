// The float network's kernels (kernel.hpp): each one this binary and CPU run
// against the plain C++ reference on random weights, the selection rules, and
// the names the configuration takes.
#include <gtest/gtest.h>

#include <cmath>

#include "gru_models.hpp"
#include "velest/nn/gru.hpp"
#include "velest/nn/kernel.hpp"

namespace velest::nn {
namespace {

/// Largest |y_kernel - y_reference| over `steps` steps of inputs swept over +-6 sigma.
template <typename Net>
double max_difference_to_reference(Kernel k, Activation act, std::size_t steps) {
  static Net ref;
  static Net net;
  const ModelSpec spec = bench::random_spec(Net::kHidden, act, 7);
  EXPECT_TRUE(select_kernel(Kernel::reference));
  EXPECT_FALSE(ref.load(spec, "ref"));
  EXPECT_TRUE(select_kernel(k));
  EXPECT_FALSE(net.load(spec, "kernel"));
  select_kernel(best_kernel());
  EXPECT_EQ(ref.kernel(), Kernel::reference);
  EXPECT_EQ(net.kernel(), k);
  double worst = 0.0;
  std::array<float, 13> x{};
  for (std::size_t t = 0; t < steps; ++t) {
    for (std::size_t i = 0; i < 13; ++i) {
      x[i] = 0.1F + 12.0F * std::sin(0.01F * static_cast<float>(t * (i + 1)));
    }
    std::array<float, 5> a{};
    std::array<float, 5> b{};
    EXPECT_TRUE(ref.forward(x, a));
    EXPECT_TRUE(net.forward(x, b));
    for (std::size_t o = 0; o < 5; ++o) {
      worst = std::max(worst, static_cast<double>(std::fabs(a[o] - b[o])));
    }
  }
  return worst;
}

TEST(Kernel, EveryKernelAgreesWithTheReference) {
  for (const Kernel k : available_kernels()) {
    for (const Activation act : {Activation::tanh, Activation::leaky_relu}) {
      const double d1 = max_difference_to_reference<Rnn1>(k, act, 500);
      const double d2 = max_difference_to_reference<Rnn2>(k, act, 500);
      // Hidden sizes that are odd multiples of 8: blocks of 8 and 16 rows, a dense head of 40 columns
      // (avx512 takes its 8-lane operations for them).
      const double d3 = max_difference_to_reference<GruNetwork<13, 5, 24, 40>>(k, act, 500);
      std::printf("%s kernel, %s: max |y - reference| %.3g (Rnn1), %.3g (Rnn2), %.3g (24, 40)\n",
                  std::string{kernel_name(k)}.c_str(), act == Activation::tanh ? "tanh" : "leaky ReLU", d1, d2, d3);
      // The golden tests' tolerance (outputs unscaled here).
      EXPECT_LE(d1, 1e-5) << kernel_name(k);
      EXPECT_LE(d2, 1e-5) << kernel_name(k);
      EXPECT_LE(d3, 1e-5) << kernel_name(k);
    }
  }
}

TEST(Kernel, AutoIsTheBestAvailableAndTheReferenceIsAlwaysThere) {
  const auto all = available_kernels();
  ASSERT_FALSE(all.empty());
  EXPECT_EQ(all.front(), Kernel::reference);
  // auto: the fastest this CPU runs, but avx512 (no faster than avx2 in the whole cycle: nn/README.md).
  EXPECT_EQ(best_kernel(), all.back() == Kernel::avx512 ? all[all.size() - 2] : all.back());
  EXPECT_NE(best_kernel(), Kernel::avx512);
  EXPECT_EQ(parse_kernel("auto").kernel, best_kernel());
  EXPECT_EQ(selected_kernel(), best_kernel());
#if defined(__x86_64__)
  EXPECT_EQ(all[1], Kernel::sse2);  // the x86-64 baseline
  __builtin_cpu_init();
  const bool avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  const bool avx512 = avx2 && __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
                      __builtin_cpu_supports("avx512vl");
  // What the installed binary must run on such a CPU.
  EXPECT_EQ(best_kernel(), avx2 ? Kernel::avx2 : Kernel::sse2);
  EXPECT_EQ(all.back() == Kernel::avx512, avx512);  // offered (and tested above) wherever the CPU has it
#elif defined(__ARM_NEON)
  EXPECT_EQ(best_kernel(), Kernel::neon);
#endif
}

TEST(Kernel, NamesParseAndBadOnesAreOneClearError) {
  for (const Kernel k : available_kernels()) {
    const KernelParse p = parse_kernel(kernel_name(k));
    EXPECT_EQ(p.kernel, k);
    EXPECT_TRUE(p.error.empty());
  }
  const KernelParse bad = parse_kernel("avx10");
  EXPECT_FALSE(bad.kernel);
  EXPECT_EQ(bad.error, "unknown kernel \"avx10\"; expected auto, reference, sse2, avx2, avx512 or neon");
#if defined(__x86_64__)
  const KernelParse neon = parse_kernel("neon");
  EXPECT_FALSE(neon.kernel);
  EXPECT_NE(neon.error.find("cannot run here"), std::string::npos) << neon.error;
  EXPECT_FALSE(select_kernel(Kernel::neon));
  EXPECT_EQ(selected_kernel(), best_kernel());  // a refused selection changes nothing
#endif
}

}  // namespace
}  // namespace velest::nn
