// Instructions per GRU step, without a benchmark library (so that the cross
// builds have it too): N steps of one network, nothing else in the counted
// function.
//   valgrind --tool=callgrind --toggle-collect='*count_steps*' count_gru [--kernel=K] rnn1 1000
// Ir / 1000 is the count per step. Under qemu-user (ARM builds), run N and 0
// steps and difference the executed instructions (tools/bench.sh, tools/qemu_icount.py).
//   which: rnn1 rnn1_leaky rnn2 fixed1 fixed1_leaky fixed2 eigen (the RTNeural stand-in)
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

#include "gru_models.hpp"
#include "velest/nn/gru.hpp"
#include "velest/nn/gru_fixed.hpp"
#include "velest/nn/kernel.hpp"

namespace {

using namespace velest::nn;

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

[[gnu::noinline]] float count_steps(bench::EigenGru& g, std::size_t n) {
  Eigen::Matrix<float, 13, 1> x = Eigen::Matrix<float, 13, 1>::Zero();
  Eigen::Matrix<float, 5, 1> y;
  float acc = 0.0F;
  for (std::size_t t = 0; t < n; ++t) {
    x[static_cast<Eigen::Index>(t % 13)] = static_cast<float>(t % 100) * 0.01F;
    g.forward(x, y);
    acc += y[0];
  }
  return acc;
}

template <typename Net>
int run(Activation act, std::size_t n) {
  static Net net;
  if (auto e = net.load(bench::random_spec(Net::kHidden, act), "count")) {
    std::fprintf(stderr, "count_gru: %s\n", e->message.c_str());
    return 1;
  }
  std::printf("%g\n", static_cast<double>(count_steps(net, n)));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  int a = 1;
  if (argc > a && std::string_view{argv[a]}.starts_with("--kernel=")) {
    const auto k = parse_kernel(std::string_view{argv[a]}.substr(9));
    if (!k.kernel) {
      std::fprintf(stderr, "count_gru: %s\n", k.error.c_str());
      return 2;
    }
    select_kernel(*k.kernel);
    ++a;
  }
  if (argc != a + 2) {
    std::fprintf(stderr,
                 "usage: count_gru [--kernel=auto|reference|sse2|avx2|avx512|neon] "
                 "rnn1|rnn1_leaky|rnn2|fixed1|fixed1_leaky|fixed2|eigen STEPS\n");
    return 2;
  }
  const std::string_view which = argv[a];
  const auto n = static_cast<std::size_t>(std::strtoul(argv[a + 1], nullptr, 10));
  std::fprintf(stderr, "count_gru: float kernel %s\n", std::string{kernel_name(selected_kernel())}.c_str());
  if (which == "rnn1") {
    return run<Rnn1>(Activation::tanh, n);
  }
  if (which == "rnn1_leaky") {
    return run<Rnn1>(Activation::leaky_relu, n);
  }
  if (which == "rnn2") {
    return run<Rnn2>(Activation::tanh, n);
  }
  if (which == "fixed1") {
    return run<FixedRnn1>(Activation::tanh, n);
  }
  if (which == "fixed1_leaky") {
    return run<FixedRnn1>(Activation::leaky_relu, n);
  }
  if (which == "fixed2") {
    return run<FixedRnn2>(Activation::tanh, n);
  }
  if (which == "eigen") {
    static bench::EigenGru g;
    std::printf("%g\n", static_cast<double>(count_steps(g, n)));
    return 0;
  }
  std::fprintf(stderr, "count_gru: unknown network \"%s\"\n", argv[a]);
  return 2;
}
