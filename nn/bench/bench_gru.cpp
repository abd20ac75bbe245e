// One time step of each GRU variant, batch 1 (the 200 Hz loop's work).
//   bench_gru [benchmark options]   (each network once per kernel: Rnn1FloatTanh/avx2, ...)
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

// Each network once per kernel this binary and CPU run ("Rnn1FloatTanh/sse2", ...).
template <typename Net>
void register_net(const char* name, Net& net, Activation act) {
  for (const Kernel k : available_kernels()) {
    const std::string full = std::string{name} + "/" + std::string{kernel_name(k)};
    benchmark::RegisterBenchmark(full.c_str(), [&net, act, k](benchmark::State& s) {
      select_kernel(k);
      bench_step(s, net, act);
    });
  }
}


}  // namespace

int main(int argc, char** argv) {
  register_net("Rnn1FloatTanh", g_rnn1, Activation::tanh);
  register_net("Rnn1FloatLeaky", g_rnn1, Activation::leaky_relu);
  register_net("Rnn2FloatTanh", g_rnn2, Activation::tanh);
  register_net("Rnn1FixedTanh", g_fixed1, Activation::tanh);
  register_net("Rnn1FixedLeaky", g_fixed1, Activation::leaky_relu);
  register_net("Rnn2FixedTanh", g_fixed2, Activation::tanh);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) {
    return 1;
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
