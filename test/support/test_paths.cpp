#include "test_paths.hpp"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>

namespace velest::test {

std::string source_path(const std::string& rel) {
  const char* s = std::getenv("VELEST_SOURCE_DIR");
  return std::string{s != nullptr ? s : VELEST_TEST_SOURCE_DIR} + "/" + rel;
}

std::string binary_path(const std::string& rel) {
  const char* s = std::getenv("VELEST_BINARY_DIR");
  return std::string{s != nullptr ? s : VELEST_TEST_BINARY_DIR} + "/" + rel;
}

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("velest_" + std::to_string(::getpid()) + "_" + name)).string();
}

}  // namespace velest::test
