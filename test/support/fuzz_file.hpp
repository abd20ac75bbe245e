#pragma once
/// @file
/// For libFuzzer targets whose parser reads a path (the public API of a file
/// reader): the input written to one scratch file per process, rewritten for
/// every input.

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace velest::test {

/// The scratch file's path, holding `data`; `suffix` names its kind (".csv").
inline const std::string& fuzz_file(const std::uint8_t* data, std::size_t size, const char* suffix) {
  static const std::string path = [suffix] {
    const char* dir = std::getenv("TMPDIR");
    return std::string{dir != nullptr ? dir : "/tmp"} + "/velest-fuzz-" + std::to_string(::getpid()) + suffix;
  }();
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr || (size > 0 && std::fwrite(data, 1, size, f) != size) || std::fclose(f) != 0) {
    std::abort();  // the scratch file itself failed: not a finding about the parser
  }
  return path;
}

}  // namespace velest::test
