#pragma once
// Loads a golden case from test/data/nn (written by tools/train/make_golden.py).
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "test_paths.hpp"
#include "velest/nn/feature_file.hpp"
#include "velest/nn/weights.hpp"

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

}  // namespace velest::nn::test
