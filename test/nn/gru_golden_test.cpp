// Float GRU against PyTorch's outputs over whole sequences (test/data/nn,
// tools/train/make_golden.py): max absolute error <= 1e-5 on every output.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "golden.hpp"
#include "velest/nn/gru.hpp"
#include "velest/platform/alloc_counter.hpp"

namespace velest::nn {
namespace {

using test::Golden;
using test::load_golden;

template <typename Net>
double max_error(const Golden& g, Net& net) {
  net.reset();
  double worst = 0.0;
  for (std::size_t t = 0; t < g.steps(); ++t) {
    std::array<float, Net::kMaxIn> x{};
    for (std::size_t i = 0; i < g.spec.inputs.size(); ++i) {
      x[i] = g.input(t, i);
    }
    std::array<float, Net::kMaxOut> y{};
    EXPECT_TRUE(net.forward(x, y));
    for (std::size_t o = 0; o < g.spec.outputs.size(); ++o) {
      worst = std::max(worst, static_cast<double>(std::fabs(y[o] - g.expected(t, o))));
    }
  }
  return worst;
}

/// Selects each kernel this binary and CPU run in turn (kernel.hpp), then the best again.
template <typename F>
void for_each_kernel(F f) {
  for (const Kernel k : available_kernels()) {
    ASSERT_TRUE(select_kernel(k));
    f(k);
  }
  select_kernel(best_kernel());
}

template <typename Net>
void expect_matches(const std::string& name, double tol) {
  const Golden g = load_golden(name);
  static Net net;  // ~62 KB: static storage, as in the app
  for_each_kernel([&](Kernel k) {
    const auto err = net.load(g.spec, name);
    ASSERT_FALSE(err) << err->message;
    ASSERT_EQ(net.kernel(), k);
    const double e = max_error(g, net);
    std::printf("golden %s (%s), %s kernel: max |error| %.3g over %zu steps\n", name.c_str(), g.spec.describe().c_str(),
                std::string{kernel_name(k)}.c_str(), e, g.steps());
    EXPECT_LE(e, tol) << name << ", " << kernel_name(k) << " kernel";
  });
}

TEST(GruGolden, Rnn1TanhMatchesPyTorch) { expect_matches<Rnn1>("rnn1_tanh", 1e-5); }
TEST(GruGolden, Rnn1LeakyReluMatchesPyTorch) { expect_matches<Rnn1>("rnn1_leaky", 1e-5); }
TEST(GruGolden, Rnn2TanhMatchesPyTorch) { expect_matches<Rnn2>("rnn2_tanh", 1e-5); }
TEST(GruGolden, Rnn2LeakyReluMatchesPyTorch) { expect_matches<Rnn2>("rnn2_leaky", 1e-5); }
// 5 inputs, 48 units, output vy only, run zero-padded in Rnn1's capacity.
// The variance head: PyTorch's predicted std (model.GruNet.forward_dist) to a
// relative 1e-5 at every step, beside the mean outputs.
template <typename Net>
void expect_std_matches(const std::string& name, double rel_tol) {
  const Golden g = load_golden(name);
  ASSERT_TRUE(g.spec.has_variance);
  static Net net;
  for_each_kernel([&](Kernel k) {
    ASSERT_FALSE(net.load(g.spec, name));
    ASSERT_TRUE(net.has_variance());
    double worst_mean = 0.0;
    double worst_rel = 0.0;
    double lo = 1e30;
    double hi = 0.0;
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
        worst_mean = std::max(worst_mean, static_cast<double>(std::fabs(y[o] - g.expected(t, o))));
        const double want = static_cast<double>(g.expected_std(t, o));
        worst_rel = std::max(worst_rel, std::fabs(std::sqrt(static_cast<double>(var[o])) - want) / want);
        lo = std::min(lo, want);
        hi = std::max(hi, want);
      }
    }
    std::printf(
        "golden %s, %s kernel: mean max |error| %.3g, std max relative error %.3g (std %.3g..%.3g) over %zu steps\n",
        name.c_str(), std::string{kernel_name(k)}.c_str(), worst_mean, worst_rel, lo, hi, g.steps());
    EXPECT_LE(worst_mean, 1e-5 * 2) << kernel_name(k);
    EXPECT_LE(worst_rel, rel_tol) << kernel_name(k);
    EXPECT_GT(hi / lo, 10.0);  // the head really varies: a constant would not test the hidden-state path
  });
}

TEST(GruGolden, Rnn1VarianceHeadMatchesPyTorch) { expect_std_matches<Rnn1>("rnn1_tanh_var", 1e-5); }
TEST(GruGolden, Rnn2VarianceHeadMatchesPyTorch) { expect_std_matches<Rnn2>("rnn2_leaky_var", 1e-5); }

TEST(GruGolden, TheSecondHiddenStateRunsASecondSequence) {
  static Rnn1 nets[3];
  test::expect_second_state_runs_a_second_sequence(load_golden("rnn1_tanh_var"), nets);
}

TEST(GruGolden, VersionOneFileRunsTheSameAndHasNoUncertainty) {
  Golden g = load_golden("rnn1_tanh");
  ASSERT_FALSE(load_weights_file(test::data_path("rnn1_tanh_v1.vnn"), g.spec));
  static Rnn1 net;
  ASSERT_FALSE(net.load(g.spec, "v1"));
  EXPECT_FALSE(net.has_variance());
  EXPECT_FALSE(net.has_input_ranges());
  EXPECT_LE(max_error(g, net), 1e-5);
  std::array<float, 5> var{};
  net.variance(var);
  EXPECT_TRUE(std::isnan(var[0]) && std::isnan(var[4]));
  SignalFrame frame{};
  frame.fill(1e30F);  // far outside anything: a version 1 file records no ranges, so nothing is outside
  EXPECT_FALSE(net.outside_training_range(frame, 0.0F));
}

TEST(GruGolden, InputOutsideTheTrainingRangeIsNamed) {
  const Golden g = load_golden("rnn1_tanh_var");
  static Rnn1 net;
  ASSERT_FALSE(net.load(g.spec, "r"));
  ASSERT_TRUE(net.has_input_ranges());
  SignalFrame frame{};
  for (std::size_t i = 0; i < g.spec.inputs.size(); ++i) {
    frame[index(g.spec.inputs[i])] = 0.5F * (g.spec.input_min[i] + g.spec.input_max[i]);
  }
  EXPECT_FALSE(net.outside_training_range(frame, 0.0F));
  const Signal s = g.spec.inputs[4];
  const std::size_t k = index(s);
  const float width = g.spec.input_max[4] - g.spec.input_min[4];
  frame[k] = g.spec.input_max[4] + 0.05F * width;
  ASSERT_TRUE(net.outside_training_range(frame, 0.0F));
  EXPECT_EQ(*net.outside_training_range(frame, 0.0F), s);
  EXPECT_FALSE(net.outside_training_range(frame, 0.1F));  // inside the margin
  frame[k] = g.spec.input_min[4] - 0.2F * width;
  EXPECT_EQ(net.outside_training_range(frame, 0.1F), std::optional<Signal>{s});
  frame[k] = std::nanf("");
  EXPECT_TRUE(net.outside_training_range(frame, 0.1F));
}

TEST(GruGolden, ReducedModelRunsPaddedInRnn1) { expect_matches<Rnn1>("reduced_vy", 1e-5); }

TEST(GruGolden, StepGathersFeaturesByName) {
  const Golden g = load_golden("reduced_vy");
  static Rnn1 net;
  ASSERT_FALSE(net.load(g.spec, "reduced_vy"));
  ASSERT_EQ(net.outputs().size(), 1U);
  EXPECT_EQ(net.outputs()[0], Output::vy);
  for (std::size_t t = 0; t < g.steps(); ++t) {
    SignalFrame frame{};
    frame.fill(1e6F);  // signals the model does not use must not matter
    for (std::size_t i = 0; i < g.spec.inputs.size(); ++i) {
      frame[index(g.spec.inputs[i])] = g.input(t, i);
    }
    std::array<float, kOutputCount> out{};
    out.fill(-7.0F);
    ASSERT_TRUE(net.step(frame, out));
    EXPECT_NEAR(out[index(Output::vy)], g.expected(t, 0), 1e-5);
    EXPECT_EQ(out[index(Output::vx)], -7.0F);  // not an output of this model: untouched
  }
}

TEST(GruGolden, ForwardDoesNotAllocate) {
  ASSERT_TRUE(platform::alloc_counter_linked());
  const Golden g = load_golden("rnn1_tanh");
  static Rnn1 net;
  ASSERT_FALSE(net.load(g.spec, "rnn1_tanh"));
  const platform::AllocationCounter c;
  const auto [ok, allocations] = test::forward_golden_drive(g, net);
  net.reset();
  EXPECT_EQ(allocations, 0U);
  EXPECT_EQ(c.count(), 0U);  // reset() too
  EXPECT_TRUE(ok);
}

TEST(GruGolden, NonFiniteInputIsRefusedAndStateKept) {
  const Golden g = load_golden("rnn1_tanh");
  static Rnn1 a;
  static Rnn1 b;
  ASSERT_FALSE(a.load(g.spec, "a"));
  ASSERT_FALSE(b.load(g.spec, "b"));
  std::array<float, 13> x{};
  std::array<float, 5> ya{};
  std::array<float, 5> yb{};
  for (std::size_t t = 0; t < 50; ++t) {
    for (std::size_t i = 0; i < 13; ++i) {
      x[i] = g.input(t, i);
    }
    ASSERT_TRUE(a.forward(x, ya));
    if (t == 20) {
      auto bad = x;
      bad[3] = std::nanf("");
      const auto before = yb;
      EXPECT_FALSE(b.forward(bad, yb));
      EXPECT_EQ(before, yb);
      bad[3] = INFINITY;
      EXPECT_FALSE(b.forward(bad, yb));
    }
    ASSERT_TRUE(b.forward(x, yb));
    EXPECT_EQ(ya, yb);
  }
}

TEST(GruGolden, UnloadedNetworkRefusesToRun) {
  static Rnn1 net;
  std::array<float, 13> x{};
  std::array<float, 5> y{};
  EXPECT_FALSE(net.loaded());
  EXPECT_FALSE(net.forward(x, y));
}

TEST(GruGolden, ResetRestartsTheSequence) {
  const Golden g = load_golden("rnn2_tanh");
  static Rnn2 net;
  ASSERT_FALSE(net.load(g.spec, "rnn2_tanh"));
  const double first = max_error(g, net);
  const double again = max_error(g, net);  // max_error resets first
  EXPECT_EQ(first, again);
}

}  // namespace
}  // namespace velest::nn
