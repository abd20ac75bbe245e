// libFuzzer target: arbitrary bytes as a truth or target CSV, through both
// readers of them: tools/features' read_grid_csv (velest-features --truth,
// the training targets) with its comment numbers, and tools/eval's
// read_truth_t0. Oracle: no crash or sanitizer report, and no exception but
// std::runtime_error (a message naming file and line); a table read is
// rectangular.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>

#include "eval_runner.hpp"
#include "fuzz_file.hpp"
#include "grid_csv.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string& path = velest::test::fuzz_file(data, size, ".truth.csv");
  try {
    const velest::tools::GridCsv csv = velest::tools::read_grid_csv(path);
    if (csv.columns.size() != csv.names.size()) {
      std::abort();
    }
    for (const auto& c : csv.columns) {
      if (c.size() != csv.rows()) {
        std::abort();
      }
    }
    (void)csv.comment_number("t0_unix_s");
    (void)csv.column("vx_m_s");
  } catch (const std::runtime_error&) {
  }
  (void)velest::eval::read_truth_t0(path);
  return 0;
}
