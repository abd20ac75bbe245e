// libFuzzer target: arbitrary text as a velest-import mapping file
// (import::parse_mapping: toml++, tables, units, dimensions). Oracle: no crash
// or sanitizer report, and no exception but ImportError (each problem one
// message naming the mapping's line).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "importer.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text{reinterpret_cast<const char*>(data), size};
  try {
    (void)velest::import::parse_mapping(text, "fuzz.toml");
  } catch (const velest::import::ImportError&) {
  }
  return 0;
}
