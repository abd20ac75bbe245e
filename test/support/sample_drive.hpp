#pragma once
/// @file
/// The committed sample drive (test/data/sim/sample.log and its ground truth),
/// read once per test binary: the frames in log order, the truth grid and the
/// truth's t0 (the drive's first 5 ms instant). Used by the tests that replay
/// the whole pipeline over it.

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

}  // namespace velest::test
