// One time step of each GRU variant, batch 1 (the 200 Hz loop's work).
//   bench_gru [benchmark options]   (each network once per kernel: BM_Rnn1FloatTanh/2 is avx2, ...)
// Instructions per step: count_gru (count_gru.cpp, tools/bench.sh).
#include <benchmark/benchmark.h>

#include <string>

#include "gru_models.hpp"
#include "velest/nn/gru.hpp"
#include "velest/nn/gru_fixed.hpp"
#include "velest/nn/kernel.hpp"

namespace {

using namespace velest::nn;

using bench::random_spec;

template <typename Net>
void bench_step(benchmark::State& state, Net& net, Activation act) {
  if (auto e = net.load(random_spec(Net::kHidden, act), "bench")) {
    state.SkipWithError(e->message.c_str());
    return;
  }
  std::array<float, 13> x{};
  std::array<float, 5> y{};
  float t = 0.0F;
  for (auto _ : state) {
    t += 0.01F;
    for (std::size_t i = 0; i < 13; ++i) {
      x[i] = t * static_cast<float>(i);
    }
    benchmark::DoNotOptimize(net.forward(x, y));
    benchmark::DoNotOptimize(y);
  }
}

// Same-run reference: the Eigen GRU that stands in for RTNeural (gru_models.hpp).
using bench::EigenGru;
EigenGru& eigen_gru() {
  static EigenGru g;
  return g;
}

void BM_Rnn1EigenReference(benchmark::State& state) {
  Eigen::Matrix<float, 13, 1> x = Eigen::Matrix<float, 13, 1>::Zero();
  Eigen::Matrix<float, 5, 1> y;
  float t = 0.0F;
  for (auto _ : state) {
    t += 0.01F;
    for (int i = 0; i < 13; ++i) {
      x[i] = t * static_cast<float>(i);
    }
    eigen_gru().forward(x, y);
    benchmark::DoNotOptimize(y);
  }
}
BENCHMARK(BM_Rnn1EigenReference);

Rnn1 g_rnn1;
Rnn2 g_rnn2;
FixedRnn1 g_fixed1;
FixedRnn2 g_fixed2;

// Each network once per kernel: the argument is the index in kernel.hpp's
// Kernel (0 reference, 1 sse2, 2 avx2, 3 neon, 4 avx512); one this binary or CPU lacks
// is skipped. The label names the kernel.
template <typename Net>
void bench_kernel(benchmark::State& s, Net& net, Activation act) {
  const auto k = static_cast<Kernel>(s.range(0));
  if (!select_kernel(k)) {
    s.SkipWithError("kernel not available here");
    return;
  }
  s.SetLabel(std::string{kernel_name(k)});
  bench_step(s, net, act);
}
void BM_Rnn1FloatTanh(benchmark::State& s) { bench_kernel(s, g_rnn1, Activation::tanh); }
void BM_Rnn1FloatLeaky(benchmark::State& s) { bench_kernel(s, g_rnn1, Activation::leaky_relu); }
void BM_Rnn2FloatTanh(benchmark::State& s) { bench_kernel(s, g_rnn2, Activation::tanh); }
void BM_Rnn1FixedTanh(benchmark::State& s) { bench_kernel(s, g_fixed1, Activation::tanh); }
void BM_Rnn1FixedLeaky(benchmark::State& s) { bench_kernel(s, g_fixed1, Activation::leaky_relu); }
void BM_Rnn2FixedTanh(benchmark::State& s) { bench_kernel(s, g_fixed2, Activation::tanh); }
BENCHMARK(BM_Rnn1FloatTanh)->DenseRange(0, 4);
BENCHMARK(BM_Rnn1FloatLeaky)->DenseRange(0, 4);
BENCHMARK(BM_Rnn2FloatTanh)->DenseRange(0, 4);
BENCHMARK(BM_Rnn1FixedTanh)->DenseRange(0, 4);
BENCHMARK(BM_Rnn1FixedLeaky)->DenseRange(0, 4);
BENCHMARK(BM_Rnn2FixedTanh)->DenseRange(0, 4);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) {
    return 1;
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
