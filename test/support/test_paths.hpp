#pragma once
/// @file
/// Where a test finds the source tree's data and the build tree: the
/// VELEST_SOURCE_DIR / VELEST_BINARY_DIR environment (ctest sets both), else
/// the trees this build was configured from, so a test binary started by hand
/// from any folder finds its files.

#include <string>

namespace velest::test {

/// `rel` under the source tree ("test/data/sim/sample.log").
[[nodiscard]] std::string source_path(const std::string& rel);
/// `rel` under the build tree.
[[nodiscard]] std::string binary_path(const std::string& rel);
/// A path named `name` under the system's temporary directory, unique to
/// this process ("velest_<pid>_<name>"), so that two test runs at once (two
/// build trees, or a second ctest beside CI) do not write each other's files.
[[nodiscard]] std::string temp_path(const std::string& name);

}  // namespace velest::test
