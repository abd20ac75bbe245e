// libFuzzer target: arbitrary text as velest's TOML configuration
// (app::parse_app_config: toml++, then every key's type and range). Oracle: no
// crash, uncaught exception or sanitizer report; a refused file says why.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

#include "velest/app/app_config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text{reinterpret_cast<const char*>(data), size};
  std::vector<std::string> errors;
  (void)velest::app::parse_app_config(text, "fuzz.toml", errors);
  for (const auto& e : errors) {
    if (e.empty()) {
      std::abort();
    }
  }
  return 0;
}
