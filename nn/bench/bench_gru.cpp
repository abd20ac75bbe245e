// One time step of each GRU variant, batch 1 (the 200 Hz loop's work).
#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <string_view>

#include "velest/nn/gru.hpp"
#include "velest/nn/gru_fixed.hpp"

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

// Same-run reference: the "plain Eigen fixed-size matrices" GRU of
// shared/notes/measured-here.md (626 ns / 5.08k instructions there), written
// the obvious way. Eigen uses FMA where the target has it (x86-64-v3 does);
// velest's own code does not contract (velest_numerics), so this is the
// speed to meet, not a numerical reference.
struct EigenGru {
  Eigen::Matrix<float, 192, 13> wi = Eigen::Matrix<float, 192, 13>::Random() * 0.3F;
  Eigen::Matrix<float, 192, 64> wh = Eigen::Matrix<float, 192, 64>::Random() * 0.3F;
  Eigen::Matrix<float, 192, 1> bi = Eigen::Matrix<float, 192, 1>::Random() * 0.3F;
  Eigen::Matrix<float, 192, 1> bh = Eigen::Matrix<float, 192, 1>::Random() * 0.3F;
  Eigen::Matrix<float, 5, 64> wd = Eigen::Matrix<float, 5, 64>::Random() * 0.3F;
  Eigen::Matrix<float, 5, 1> bd = Eigen::Matrix<float, 5, 1>::Zero();
  Eigen::Matrix<float, 64, 1> h = Eigen::Matrix<float, 64, 1>::Zero();
  void forward(const Eigen::Matrix<float, 13, 1>& x, Eigen::Matrix<float, 5, 1>& y) noexcept {
    const Eigen::Matrix<float, 192, 1> gi = wi * x + bi;
    const Eigen::Matrix<float, 192, 1> gh = wh * h + bh;
    const Eigen::Matrix<float, 128, 1> rz = (gi.head<128>() + gh.head<128>()).array().logistic().matrix();
    const Eigen::Matrix<float, 64, 1> n =
        (gi.tail<64>().array() + rz.head<64>().array() * gh.tail<64>().array()).tanh().matrix();
    h = ((1.0F - rz.tail<64>().array()) * n.array() + rz.tail<64>().array() * h.array()).matrix();
    y = wd * h + bd;
  }
};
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

[[gnu::noinline]] float count_eigen(std::size_t n) {
  Eigen::Matrix<float, 13, 1> x = Eigen::Matrix<float, 13, 1>::Zero();
  Eigen::Matrix<float, 5, 1> y;
  float acc = 0.0F;
  for (std::size_t t = 0; t < n; ++t) {
    x[static_cast<Eigen::Index>(t % 13)] = static_cast<float>(t % 100) * 0.01F;
    eigen_gru().forward(x, y);
    acc += y[0];
  }
  return acc;
}

Rnn1 g_rnn1;
Rnn2 g_rnn2;
FixedRnn1 g_fixed1;
FixedRnn2 g_fixed2;

void BM_Rnn1FloatTanh(benchmark::State& s) { bench_step(s, g_rnn1, Activation::tanh); }
void BM_Rnn1FloatLeaky(benchmark::State& s) { bench_step(s, g_rnn1, Activation::leaky_relu); }
void BM_Rnn2FloatTanh(benchmark::State& s) { bench_step(s, g_rnn2, Activation::tanh); }
BENCHMARK(BM_Rnn1FloatTanh);
BENCHMARK(BM_Rnn1FloatLeaky);
void BM_Rnn1FixedTanh(benchmark::State& s) { bench_step(s, g_fixed1, Activation::tanh); }
void BM_Rnn1FixedLeaky(benchmark::State& s) { bench_step(s, g_fixed1, Activation::leaky_relu); }
void BM_Rnn2FixedTanh(benchmark::State& s) { bench_step(s, g_fixed2, Activation::tanh); }
BENCHMARK(BM_Rnn2FloatTanh);
BENCHMARK(BM_Rnn1FixedTanh);
BENCHMARK(BM_Rnn1FixedLeaky);
BENCHMARK(BM_Rnn2FixedTanh);

// Instruction counts per step, without the benchmark library's own work:
//   valgrind --tool=callgrind --toggle-collect='*count_steps*' bench_gru --count-steps=rnn1 1000
// (--toggle-collect='*count_eigen*' for --count-steps=eigen)
// Ir / 1000 is the count per step (the load is outside the collected function).
template <typename Net>
[[gnu::noinline]] float count_steps(Net& net, std::size_t n) {
  std::array<float, 13> x{};
  std::array<float, 5> y{};
  float acc = 0.0F;
  for (std::size_t t = 0; t < n; ++t) {
    x[t % 13] = static_cast<float>(t % 100) * 0.01F;
    (void)net.forward(x, y);
    acc += y[0];
  }
  return acc;
}

template <typename Net>
int count_main(Net& net, Activation act, std::size_t n) {
  if (auto e = net.load(random_spec(Net::kHidden, act), "count")) {
    std::fprintf(stderr, "%s\n", e->message.c_str());
    return 1;
  }
  std::printf("%g\n", static_cast<double>(count_steps(net, n)));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // --kernel=NAME (first argument): the float kernel the networks load with (default auto).
  if (argc >= 2 && std::string_view{argv[1]}.starts_with("--kernel=")) {
    const auto k = parse_kernel(std::string_view{argv[1]}.substr(9));
    if (!k.kernel) {
      std::fprintf(stderr, "bench_gru: %s\n", k.error.c_str());
      return 2;
    }
    select_kernel(*k.kernel);
    argv[1] = argv[0];
    ++argv;
    --argc;
  }
  std::fprintf(stderr, "bench_gru: float kernel %s\n", std::string{kernel_name(selected_kernel())}.c_str());
  if (argc == 3 && std::string_view{argv[1]}.starts_with("--count-steps=")) {
    const std::string_view which = std::string_view{argv[1]}.substr(14);
    const auto n = static_cast<std::size_t>(std::strtoul(argv[2], nullptr, 10));
    if (which == "rnn1") {
      return count_main(g_rnn1, Activation::tanh, n);
    }
    if (which == "rnn1_leaky") {
      return count_main(g_rnn1, Activation::leaky_relu, n);
    }
    if (which == "rnn2") {
      return count_main(g_rnn2, Activation::tanh, n);
    }
    if (which == "fixed1") {
      return count_main(g_fixed1, Activation::tanh, n);
    }
    if (which == "fixed1_leaky") {
      return count_main(g_fixed1, Activation::leaky_relu, n);
    }
    if (which == "fixed2") {
      return count_main(g_fixed2, Activation::tanh, n);
    }
    if (which == "eigen") {
      (void)eigen_gru();  // initialise outside the counted function
      std::printf("%g\n", static_cast<double>(count_eigen(n)));
      return 0;
    }
    std::fprintf(stderr, "bench_gru: --count-steps=rnn1|rnn1_leaky|rnn2|fixed1|fixed1_leaky|fixed2|eigen N\n");
    return 2;
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) {
    return 1;
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
