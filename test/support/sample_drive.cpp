#include "sample_drive.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <optional>

#include "test_paths.hpp"

namespace velest::test {

const SampleDrive& sample_drive() {
  static const SampleDrive d = [] {
    SampleDrive out;
    drivers::CandumpReader r;
    EXPECT_TRUE(r.open(source_path("test/data/sim/sample.log").c_str()));
    drivers::CandumpRecord rec{};
    while (r.next(rec)) {
      out.frames.push_back(rec);
    }
    out.truth = tools::read_grid_csv(source_path("test/data/sim/sample.truth.csv"));
    const std::optional<double> t0_s = out.truth.comment_number("t0_unix_s");
    EXPECT_TRUE(t0_s.has_value()) << "sample.truth.csv has no t0_unix_s";
    out.t0 = static_cast<estimation::TimeNs>(std::llround(t0_s.value_or(0.0) * 1e6)) * 1000;
    return out;
  }();
  return d;
}

}  // namespace velest::test
