#include "grid_csv.hpp"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace velest::tools {
namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream is{line};
  while (std::getline(is, cell, ',')) {
    out.push_back(cell);
  }
  if (!line.empty() && line.back() == ',') {
    out.emplace_back();
  }
  return out;
}

double to_number(const std::string& s) {
  double v = std::numeric_limits<double>::quiet_NaN();
  const auto* end = s.data() + s.size();
  const auto r = std::from_chars(s.data(), end, v);
  if (r.ec != std::errc{} || r.ptr != end) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  return v;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) {
    return {};
  }
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

}  // namespace

std::optional<std::size_t> GridCsv::column(const std::string& name) const {
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) {
      return i;
    }
  }
  return std::nullopt;
}

std::optional<double> GridCsv::comment_number(const std::string& key) const {
  const auto it = comments.find(key);
  if (it == comments.end()) {
    return std::nullopt;
  }
  const double v = to_number(it->second);
  return std::isnan(v) ? std::nullopt : std::optional<double>{v};
}

GridCsv read_grid_csv(const std::string& path) {
  std::ifstream in{path};
  if (!in) {
    throw std::runtime_error(path + ": cannot open: " + std::strerror(errno));
  }
  GridCsv csv;
  csv.path = path;
  std::string line;
  std::size_t lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') {
      line.pop_back();
    }
    if (line.empty()) {
      continue;
    }
    if (line.front() == '#') {
      const auto colon = line.find(':');
      if (colon != std::string::npos) {
        csv.comments.emplace(trim(line.substr(1, colon - 1)), trim(line.substr(colon + 1)));
      }
      continue;
    }
    const auto cells = split(line);
    if (csv.names.empty()) {
      for (const auto& c : cells) {
        csv.names.push_back(trim(c));
      }
      csv.columns.resize(csv.names.size());
      continue;
    }
    if (cells.size() != csv.names.size()) {
      throw std::runtime_error(path + ":" + std::to_string(lineno) + ": " + std::to_string(cells.size()) +
                               " cells, the header has " + std::to_string(csv.names.size()));
    }
    for (std::size_t i = 0; i < cells.size(); ++i) {
      csv.columns[i].push_back(to_number(cells[i]));
    }
  }
  if (csv.names.empty()) {
    throw std::runtime_error(path + ": no header row");
  }
  return csv;
}

}  // namespace velest::tools
