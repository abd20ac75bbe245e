#pragma once
// A CSV of values on a time grid with '#' comment lines before the header row
// (the simulator's <drive>.truth.csv, the reference pipeline's targets).
// Off-car tool code: allocates, throws std::runtime_error with file:line.

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace velest::tools {

struct GridCsv {
  std::string path;
  std::map<std::string, std::string> comments;  ///< "# key: value" lines
  std::vector<std::string> names;               ///< header row
  std::vector<std::vector<double>> columns;     ///< numeric columns (NaN where a cell is not a number)

  [[nodiscard]] std::optional<std::size_t> column(const std::string& name) const;
  [[nodiscard]] std::size_t rows() const { return columns.empty() ? 0 : columns.front().size(); }
  /// A numeric "# key: value" comment, or nullopt.
  [[nodiscard]] std::optional<double> comment_number(const std::string& key) const;
};

/// Reads `path`; throws on a missing file, a ragged row or a missing header.
[[nodiscard]] GridCsv read_grid_csv(const std::string& path);

}  // namespace velest::tools
