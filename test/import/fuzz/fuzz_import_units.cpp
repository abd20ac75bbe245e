// libFuzzer target: arbitrary text as a unit name (import::find_unit, the
// table every mapping's `unit = "..."` goes through) and as a velest unit
// (dimension_of_velest_unit). Oracle: no crash or sanitizer report; a unit
// found has a finite, non-zero factor to SI.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "units.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text{reinterpret_cast<const char*>(data), size};
  if (const auto u = velest::import::find_unit(text)) {
    if (!std::isfinite(u->to_si) || u->to_si == 0.0) {
      std::abort();
    }
  }
  (void)velest::import::dimension_of_velest_unit(text);
  return 0;
}
