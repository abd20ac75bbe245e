#pragma once
// Helpers of the importer tests: a scratch folder, files written from strings.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "importer.hpp"
#include "test_paths.hpp"
#include "velest/app/car.hpp"
#include "velest/app/config_reader.hpp"

namespace velest::import::testing {

inline std::string src(const std::string& rel) { return velest::test::source_path(rel); }

inline std::string bin(const std::string& rel) { return velest::test::binary_path(rel); }

/// A fresh folder under the temp dir, removed at the end of the test.
class Scratch {
 public:
  explicit Scratch(const std::string& name) : dir_{velest::test::temp_path("import_" + name)} {
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  ~Scratch() { std::filesystem::remove_all(dir_); }
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;

  [[nodiscard]] std::string path(const std::string& file) const { return (dir_ / file).string(); }
  std::string write(const std::string& file, const std::string& text) const {
    std::ofstream{path(file), std::ios::binary} << text;
    return path(file);
  }

 private:
  std::filesystem::path dir_;
};

inline app::CarConfig reference_car() {
  auto r = app::ConfigReader::from_file(src("app/config/fs-car.toml"));
  app::CarConfig car = app::read_car(r);
  EXPECT_TRUE(r.ok());
  return car;
}

/// The ImportError message of `f`, or "" when it does not throw.
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const ImportError& e) {
    return e.what();
  }
  return "";
}

}  // namespace velest::import::testing
