// libFuzzer target: arbitrary text as `velest replay --cycles-at` instants
// (app::parse_instants). Oracle: no crash or sanitizer report; accepted
// instants are sorted and non-negative, a refusal names its line.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "velest/app/log_time.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text{reinterpret_cast<const char*>(data), size};
  std::string error;
  const auto t = velest::app::parse_instants(text, error);
  if (!t) {
    if (error.rfind("line ", 0) != 0) {
      std::abort();
    }
    return 0;
  }
  for (std::size_t i = 0; i < t->size(); ++i) {
    if ((*t)[i] < 0 || (i > 0 && (*t)[i - 1] > (*t)[i])) {
      std::abort();
    }
  }
  return 0;
}
