// libFuzzer target: arbitrary text into the candump line parser and the file
// reader. Oracle: no crash or sanitizer report; every accepted line formats
// back to a line that parses to the same frame, interface and microsecond time.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string_view>

#include "velest/drivers/candump.hpp"

using namespace velest::drivers;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text{reinterpret_cast<const char*>(data), size};
  std::size_t start = 0;
  while (start <= text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) {
      end = text.size();
    }
    CandumpRecord r;
    if (parse_candump_line(text.substr(start, end - start), r) == CandumpError::kNone) {
      std::array<char, 64> buf{};
      const std::size_t n = format_candump_line(r.timestamp_ns, r.interface(), r.frame, buf.data(), buf.size());
      if (n == 0 && !r.interface().empty()) {
        __builtin_trap();
      }
      CandumpRecord back;
      if (n > 0) {
        if (parse_candump_line(std::string_view(buf.data(), n), back) != CandumpError::kNone ||
            !(back.frame == r.frame) || back.interface() != r.interface() ||
            back.timestamp_ns != r.timestamp_ns / 1000 * 1000) {
          __builtin_trap();
        }
      }
    }
    start = end + 1;
  }
  // the same bytes as a file through the reader (line splitting, long lines)
  if (size > 0) {
    std::FILE* f = fmemopen(const_cast<std::uint8_t*>(data), size, "r");
    if (f != nullptr) {
      CandumpReader reader;
      reader.attach(f);
      CandumpRecord rec;
      std::size_t records = 0;
      while (reader.next(rec)) {
        ++records;
      }
      if (records != reader.records() || reader.issue_count() > CandumpReader::kKeptIssues) {
        __builtin_trap();
      }
      std::fclose(f);
    }
  }
  return 0;
}
