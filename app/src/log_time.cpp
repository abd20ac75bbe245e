#include "velest/app/log_time.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>

#include "velest/platform/read_file.hpp"

namespace velest::app {

std::optional<std::vector<estimation::TimeNs>> parse_instants(std::string_view text, std::string& error) {
  constexpr double kMaxSeconds = 9e9;  // keeps the nanoseconds inside int64 (year 2255), as candump's parser
  std::vector<estimation::TimeNs> out;
  std::size_t line_no = 0;
  while (!text.empty()) {
    ++line_no;
    const std::size_t nl = text.find('\n');
    std::string_view line = text.substr(0, nl);
    text = nl == std::string_view::npos ? std::string_view{} : text.substr(nl + 1);
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t')) {
      line.remove_suffix(1);
    }
    while (!line.empty() && (line.front() == ' ' || line.front() == '\t')) {
      line.remove_prefix(1);
    }
    if (line.empty() || line.front() == '#') {
      continue;
    }
    double s = 0.0;
    const auto [end, ec] = std::from_chars(line.data(), line.data() + line.size(), s, std::chars_format::fixed);
    if (ec != std::errc{} || end != line.data() + line.size() || !(s >= 0.0 && s <= kMaxSeconds)) {
      error = "line " + std::to_string(line_no) + ": \"" + std::string{line.substr(0, 40)} +
              "\" is not a time in seconds since the epoch (0 to 9e9, e.g. 1780308000.005000)";
      return std::nullopt;
    }
    out.push_back(static_cast<estimation::TimeNs>(std::llround(s * 1e6)) * 1000);
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::optional<std::vector<estimation::TimeNs>> read_instants(const std::string& path, std::string& error) {
  std::vector<std::uint8_t> bytes;
  if (const auto err = platform::read_file(path, bytes)) {
    error = *err;
    return std::nullopt;
  }
  return parse_instants({reinterpret_cast<const char*>(bytes.data()), bytes.size()}, error);
}

}  // namespace velest::app
