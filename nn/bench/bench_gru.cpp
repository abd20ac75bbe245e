// One time step of each GRU variant, batch 1 (the 200 Hz loop's work).
#include <benchmark/benchmark.h>

#include <random>

#include "velest/nn/gru.hpp"

namespace {

using namespace velest::nn;

ModelSpec random_spec(std::span<const std::size_t> hidden, Activation act) {
  std::mt19937 rng{42};
  std::uniform_real_distribution<float> u{-0.3F, 0.3F};
  ModelSpec s;
  s.activation = act;
  s.leaky_slope = 0.2F;
  s.sample_rate_hz = 200.0F;
  s.inputs.assign(kPaperFeatures.begin(), kPaperFeatures.end());
  for (const auto& o : kOutputs) {
    s.outputs.push_back(o.output);
  }
  s.input_mean.assign(13, 0.1F);
  s.input_std.assign(13, 2.0F);
  s.output_mean.assign(5, 0.0F);
  s.output_std.assign(5, 1.0F);
  std::size_t in = 13;
  for (const std::size_t h : hidden) {
    GruLayerWeights l;
    l.input_size = in;
    l.hidden_size = h;
    for (auto* v : {&l.w_ih, &l.w_hh, &l.b_ih, &l.b_hh}) {
      const std::size_t n = v == &l.w_ih ? 3 * h * in : (v == &l.w_hh ? 3 * h * h : 3 * h);
      for (std::size_t i = 0; i < n; ++i) {
        v->push_back(u(rng));
      }
    }
    s.layers.push_back(l);
    in = h;
  }
  for (std::size_t i = 0; i < 5 * in; ++i) {
    s.dense_w.push_back(u(rng));
  }
  s.dense_b.assign(5, 0.0F);
  return s;
}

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

Rnn1 g_rnn1;
Rnn2 g_rnn2;

void BM_Rnn1FloatTanh(benchmark::State& s) { bench_step(s, g_rnn1, Activation::tanh); }
void BM_Rnn1FloatLeaky(benchmark::State& s) { bench_step(s, g_rnn1, Activation::leaky_relu); }
void BM_Rnn2FloatTanh(benchmark::State& s) { bench_step(s, g_rnn2, Activation::tanh); }
BENCHMARK(BM_Rnn1FloatTanh);
BENCHMARK(BM_Rnn1FloatLeaky);
BENCHMARK(BM_Rnn2FloatTanh);

}  // namespace

BENCHMARK_MAIN();
