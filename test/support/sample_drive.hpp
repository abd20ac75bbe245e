#pragma once
/// @file
/// The committed sample drive (test/data/sim/sample.log and its ground truth),
/// read once per test binary: the frames in log order, the truth grid and the
/// truth's t0 (the drive's first 5 ms instant). Used by the tests that replay
/// the whole pipeline over it.

#include <cmath>
#include <cstddef>
#include <vector>

#include "grid_csv.hpp"
#include "velest/drivers/candump.hpp"
#include "velest/estimation/samples.hpp"

namespace velest::test {

struct SampleDrive {
  std::vector<drivers::CandumpRecord> frames;
  tools::GridCsv truth;
  estimation::TimeNs t0{0};  ///< the truth's `t0_unix_s`, in ns
};

/// The sample drive, read on first use (a missing or unreadable file fails the calling test).
[[nodiscard]] const SampleDrive& sample_drive();

/// The RMSE of one output of a replay of the sample drive (one estimate per truth row, its output
/// `value[out_index]`) against the truth's column `truth_col`, from `from_s` seconds on.
template <typename Estimates>
[[nodiscard]] double rmse_against_truth(const Estimates& est, const char* truth_col, std::size_t out_index,
                                        double from_s) {
  const auto& t = sample_drive().truth;
  const auto& col = t.columns[*t.column(truth_col)];
  double sum = 0.0;
  std::size_t n = 0;
  for (auto k = static_cast<std::size_t>(from_s / 0.005); k < est.size(); ++k) {
    const double e = est[k].value[out_index] - col[k];
    sum += e * e;
    ++n;
  }
  return std::sqrt(sum / static_cast<double>(n));
}

}  // namespace velest::test
