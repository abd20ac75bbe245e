// Fixed-point GRU against PyTorch's float outputs on the golden sequences, and
// its number formats. Tolerances are in units of each output's std (the
// normalised outputs the network computes), measured over whole sequences.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "golden.hpp"
#include "velest/nn/gru.hpp"
#include "velest/nn/gru_fixed.hpp"
#include "velest/nn/kernel.hpp"
#include "velest/platform/alloc_counter.hpp"

namespace velest::nn {
namespace {

using test::Golden;
using test::load_golden;

struct Errors {
  double max_norm = 0.0;   ///< max |error| / output std
  double rmse_norm = 0.0;  ///< RMSE / output std, all outputs
};

template <typename Net>
Errors errors(const Golden& g, Net& net, std::vector<float>* outputs = nullptr) {
  net.reset();
  Errors e;
  double se = 0.0;
  std::size_t n = 0;
  for (std::size_t t = 0; t < g.steps(); ++t) {
    std::array<float, Net::kMaxIn> x{};
    for (std::size_t i = 0; i < g.spec.inputs.size(); ++i) {
      x[i] = g.input(t, i);
    }
    std::array<float, Net::kMaxOut> y{};
    EXPECT_TRUE(net.forward(x, y));
    if (outputs != nullptr) {
      outputs->insert(outputs->end(), y.begin(), y.end());
    }
    for (std::size_t o = 0; o < g.spec.outputs.size(); ++o) {
      const double d = (y[o] - g.expected(t, o)) / g.spec.output_std[o];
      e.max_norm = std::max(e.max_norm, std::fabs(d));
      se += d * d;
      ++n;
    }
  }
  e.rmse_norm = std::sqrt(se / static_cast<double>(n));
  return e;
}

template <typename Net>
void expect_close(const std::string& name, double max_tol, double rmse_tol) {
  const Golden g = load_golden(name);
  static Net net;
  // Every kernel (kernel.hpp) this binary and CPU run, each giving the reference kernel's bits.
  std::vector<float> reference;
  for (const Kernel k : available_kernels()) {
    ASSERT_TRUE(select_kernel(k));
    const auto err = net.load(g.spec, name);
    ASSERT_FALSE(err) << err->message;
    ASSERT_EQ(net.kernel(), k);
    std::vector<float> y;
    const Errors e = errors(g, net, &y);
    std::printf("fixed golden %s, %s kernel: max |error| %.3g std, RMSE %.3g std over %zu steps\n", name.c_str(),
                std::string{kernel_name(k)}.c_str(), e.max_norm, e.rmse_norm, g.steps());
    EXPECT_LE(e.max_norm, max_tol) << name << ", " << kernel_name(k);
    EXPECT_LE(e.rmse_norm, rmse_tol) << name << ", " << kernel_name(k);
    if (k == Kernel::reference) {
      reference = y;
    } else {
      EXPECT_EQ(y, reference) << name << ": the " << kernel_name(k) << " kernel's outputs differ from the reference's";
    }
  }
  select_kernel(best_kernel());
}

// The golden weights are 2-2.5x PyTorch's initialisation, so the gates saturate
// often: a harder case for int16 than a trained model.
TEST(GruFixedGolden, Rnn1Tanh) { expect_close<FixedRnn1>("rnn1_tanh", 0.02, 0.004); }
TEST(GruFixedGolden, Rnn1LeakyRelu) { expect_close<FixedRnn1>("rnn1_leaky", 0.02, 0.004); }
TEST(GruFixedGolden, Rnn2Tanh) { expect_close<FixedRnn2>("rnn2_tanh", 0.02, 0.004); }
TEST(GruFixedGolden, Rnn2LeakyRelu) { expect_close<FixedRnn2>("rnn2_leaky", 0.02, 0.004); }
TEST(GruFixedGolden, ReducedModelRunsPaddedInRnn1) { expect_close<FixedRnn1>("reduced_vy", 0.02, 0.004); }

// The variance head in fixed point runs on the dequantised hidden state: its
// std is within a few percent of PyTorch's (the hidden state's quantisation
// error through the log-variance weights), as is the mean.
template <typename Net>
void expect_std_close(const std::string& name, double rel_tol) {
  const Golden g = load_golden(name);
  static Net net;
  ASSERT_FALSE(net.load(g.spec, name));
  ASSERT_TRUE(net.has_variance());
  double worst = 0.0;
  double sum = 0.0;
  std::size_t n = 0;
  for (std::size_t t = 0; t < g.steps(); ++t) {
    std::array<float, Net::kMaxIn> x{};
    for (std::size_t i = 0; i < g.spec.inputs.size(); ++i) {
      x[i] = g.input(t, i);
    }
    std::array<float, Net::kMaxOut> y{};
    std::array<float, Net::kMaxOut> var{};
    ASSERT_TRUE(net.forward(x, y));
    net.variance(var);
    for (std::size_t o = 0; o < g.spec.outputs.size(); ++o) {
      const double rel =
          std::fabs(std::sqrt(static_cast<double>(var[o])) / static_cast<double>(g.expected_std(t, o)) - 1.0);
      worst = std::max(worst, rel);
      sum += rel;
      ++n;
    }
  }
  std::printf("fixed golden %s: std relative error max %.3g, mean %.3g\n", name.c_str(), worst,
              sum / static_cast<double>(n));
  EXPECT_LE(worst, rel_tol);
  EXPECT_LE(sum / static_cast<double>(n), rel_tol / 5);
}

TEST(GruFixedGolden, Rnn1TanhVarianceHead) {
  expect_close<FixedRnn1>("rnn1_tanh_var", 0.02, 0.004);
  expect_std_close<FixedRnn1>("rnn1_tanh_var", 0.05);
}
TEST(GruFixedGolden, Rnn2LeakyReluVarianceHead) {
  expect_close<FixedRnn2>("rnn2_leaky_var", 0.02, 0.004);
  expect_std_close<FixedRnn2>("rnn2_leaky_var", 0.05);
}

TEST(GruFixedGolden, TheSecondHiddenStateRunsASecondSequence) {
  static FixedRnn1 nets[3];
  test::expect_second_state_runs_a_second_sequence(load_golden("rnn1_tanh_var"), nets);
}

TEST(GruFixed, TablesAreAccurate) {
  const auto& t = fixed::tables();
  double worst_s = 0.0;
  double worst_t = 0.0;
  for (int q = -32768; q < 32768; q += 7) {
    const double x = q / 4096.0;
    const std::int32_t s = detail::fixed_lookup(t.sigmoid.data(), q);
    worst_s = std::max(worst_s, std::fabs(s / 32767.0 - 1.0 / (1.0 + std::exp(-x))));
    const std::int32_t th = detail::fixed_lookup(t.tanh.data(), q);
    worst_t = std::max(worst_t, std::fabs(th / 32767.0 - std::tanh(x)));
  }
  std::printf("table max error: sigmoid %.3g, tanh %.3g\n", worst_s, worst_t);
  EXPECT_LT(worst_s, 1e-4);
  EXPECT_LT(worst_t, 1.5e-4);
  EXPECT_GE(detail::fixed_lookup(t.tanh.data(), 1000000), 32760);  // saturates, no wrap
}

TEST(GruFixed, WeightScaleKeepsAccumulatorsInRange) {
  EXPECT_EQ(fixed::weight_frac_bits(0.5F, 10.0F), 12);    // 10 * 2^12 * 2^15 < 2^31
  EXPECT_EQ(fixed::weight_frac_bits(1.5F, 1.5F), 14);     // int16 limit: 1.5 * 2^14 < 32767
  EXPECT_FALSE(fixed::weight_frac_bits(0.1F, 40000.0F));  // no f >= 1 fits
}

TEST(GruFixed, HugeWeightsAreRefused) {
  Golden g = load_golden("rnn2_tanh");
  for (auto& w : g.spec.layers[0].w_hh) {
    w *= 1e5F;
  }
  static FixedRnn2 net;
  const auto e = net.load(g.spec, "big.vnn");
  ASSERT_TRUE(e);
  EXPECT_EQ(e->code, LoadErrorCode::bad_value);
  EXPECT_NE(e->message.find("too large for the fixed-point formats"), std::string::npos) << e->message;
}

TEST(GruFixed, ForwardDoesNotAllocateAndRefusesNaN) {
  ASSERT_TRUE(platform::alloc_counter_linked());
  const Golden g = load_golden("rnn1_tanh");
  static FixedRnn1 net;
  ASSERT_FALSE(net.load(g.spec, "rnn1_tanh"));
  const auto [ok, allocations] = test::forward_golden_drive(g, net);
  EXPECT_EQ(allocations, 0U);
  EXPECT_TRUE(ok);
  std::array<float, FixedRnn1::kMaxIn> x{};
  std::array<float, FixedRnn1::kMaxOut> y{};
  x[0] = std::nanf("");
  EXPECT_FALSE(net.forward(x, y));
}

}  // namespace
}  // namespace velest::nn
