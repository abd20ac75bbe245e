#pragma once
// Loads a golden case from test/data/nn (written by tools/train/make_golden.py).
#include <gtest/gtest.h>

#include <array>
#include <cstdlib>
#include <string>
#include <utility>

#include "test_paths.hpp"
#include "velest/nn/feature_file.hpp"
#include "velest/nn/weights.hpp"
#include "velest/platform/alloc_counter.hpp"

namespace velest::nn::test {

inline std::string data_path(const std::string& file) { return velest::test::source_path("test/data/nn/" + file); }

struct Golden {
  ModelSpec spec;
  FeatureTable table;  ///< inputs (spec order), expected.<output>, then (variance head) expected_std.<output>
  [[nodiscard]] std::size_t steps() const { return table.rows(); }
  [[nodiscard]] float input(std::size_t t, std::size_t i) const { return table.at(t, i); }
  [[nodiscard]] float expected(std::size_t t, std::size_t o) const { return table.at(t, spec.inputs.size() + o); }
  /// PyTorch's predicted standard deviation of output o (cases with a variance head).
  [[nodiscard]] float expected_std(std::size_t t, std::size_t o) const {
    return table.at(t, spec.inputs.size() + spec.outputs.size() + o);
  }
};

inline Golden load_golden(const std::string& case_name) {
  Golden g;
  const auto e1 = load_weights_file(data_path(case_name + ".vnn"), g.spec);
  EXPECT_FALSE(e1) << e1->message;
  const auto e2 = read_feature_file(data_path(case_name + ".vfeat"), g.table);
  EXPECT_FALSE(e2) << e2->message;
  EXPECT_EQ(g.table.columns.size(), g.spec.inputs.size() + g.spec.outputs.size() * (g.spec.has_variance ? 2U : 1U));
  for (std::size_t i = 0; i < g.spec.inputs.size() && i < g.table.columns.size(); ++i) {
    EXPECT_EQ(g.table.columns[i].name, name(g.spec.inputs[i]));
  }
  return g;
}

// The golden drive, every step, through a loaded network's forward(), with the heap allocations over the
// loop counted: {every step ran, allocations}.
template <typename Net>
std::pair<bool, std::size_t> forward_golden_drive(const Golden& g, Net& net) {
  std::array<float, Net::kMaxIn> x{};
  std::array<float, Net::kMaxOut> y{};
  bool ok = true;
  const platform::AllocationCounter c;
  for (std::size_t t = 0; t < g.steps(); ++t) {
    for (std::size_t i = 0; i < g.spec.inputs.size(); ++i) {
      x[i] = g.input(t, i);
    }
    ok = net.forward(x, y) && ok;
  }
  return {ok, c.count()};
}

// swap_state(): a second sequence (the golden drive backwards) stepped on a network's second hidden state
// between two swaps leaves the first sequence's outputs as they were and gets what a network of its own
// would, bit for bit, variances included; reset() zeroes both states. nets: the network under test and two
// references (static storage: the networks are large).
template <typename Net>
void expect_second_state_runs_a_second_sequence(const Golden& g, Net (&nets)[3]) {
  Net& both = nets[0];
  Net& first = nets[1];
  Net& second = nets[2];
  for (Net* n : {&both, &first, &second}) {
    ASSERT_FALSE(n->load(g.spec, "golden"));
  }
  for (std::size_t t = 0; t < g.steps(); ++t) {
    std::array<float, Net::kMaxIn> x{};
    std::array<float, Net::kMaxIn> x2{};
    for (std::size_t i = 0; i < g.spec.inputs.size(); ++i) {
      x[i] = g.input(t, i);
      x2[i] = g.input(g.steps() - 1 - t, i);
    }
    std::array<float, Net::kMaxOut> y{}, y2{}, ref{}, ref2{}, v2{}, ref_v2{};
    ASSERT_TRUE(both.forward(x, y));
    both.swap_state();
    ASSERT_TRUE(both.forward(x2, y2));
    both.variance(v2);
    both.swap_state();
    ASSERT_TRUE(first.forward(x, ref));
    ASSERT_TRUE(second.forward(x2, ref2));
    second.variance(ref_v2);
    ASSERT_EQ(y, ref) << "step " << t;
    ASSERT_EQ(y2, ref2) << "step " << t;
    ASSERT_EQ(v2, ref_v2) << "step " << t;
  }
  both.reset();
  both.swap_state();
  first.reset();
  const std::array<float, Net::kMaxIn> x{};
  std::array<float, Net::kMaxOut> y{}, ref{};
  ASSERT_TRUE(both.forward(x, y));
  ASSERT_TRUE(first.forward(x, ref));
  EXPECT_EQ(y, ref);
}

}  // namespace velest::nn::test
