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

template <typename Net>
void expect_matches(const std::string& name, double tol) {
  const Golden g = load_golden(name);
  static Net net;  // ~62 KB: static storage, as in the app
  const auto err = net.load(g.spec, name);
  ASSERT_FALSE(err) << err->message;
  const double e = max_error(g, net);
  std::printf("golden %s (%s): max |error| %.3g over %zu steps\n", name.c_str(), g.spec.describe().c_str(), e,
              g.steps());
  EXPECT_LE(e, tol) << name;
}

TEST(GruGolden, Rnn1TanhMatchesPyTorch) { expect_matches<Rnn1>("rnn1_tanh", 1e-5); }
TEST(GruGolden, Rnn1LeakyReluMatchesPyTorch) { expect_matches<Rnn1>("rnn1_leaky", 1e-5); }
TEST(GruGolden, Rnn2TanhMatchesPyTorch) { expect_matches<Rnn2>("rnn2_tanh", 1e-5); }
TEST(GruGolden, Rnn2LeakyReluMatchesPyTorch) { expect_matches<Rnn2>("rnn2_leaky", 1e-5); }
// 5 inputs, 48 units, output vy only, run zero-padded in Rnn1's capacity.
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
  std::array<float, 13> x{};
  std::array<float, 5> y{};
  bool ok = true;
  const platform::AllocationCounter c;
  for (std::size_t t = 0; t < g.steps(); ++t) {
    for (std::size_t i = 0; i < 13; ++i) {
      x[i] = g.input(t, i);
    }
    ok = net.forward(x, y) && ok;
  }
  net.reset();
  EXPECT_EQ(c.count(), 0U);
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
