// libFuzzer target: arbitrary bytes as a team's CSV file through velest-import
// (import::import_csv with a mapping of every kind of column: time in ms, g,
// deg/s, km/h, rpm at the motor, deg, a reference in km/h; the CSV number and
// field parsers, gaps, ranges). Oracle: no crash or sanitizer report, and no
// exception but ImportError; an import's frames are in time order.
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "fuzz_file.hpp"
#include "importer.hpp"
#include "velest/app/config_reader.hpp"

namespace vi = velest::import;

namespace {
const vi::Mapping& mapping() {
  static const vi::Mapping m = vi::parse_mapping(R"(
[csv]
time_column = ["t_ms", "time"]
time_unit = "ms"
max_gap_s = 0.5
[signals]
imu1_ax = { column = "ax", unit = "g" }
imu1_ay = { column = "ay", unit = "g", scale = -1 }
imu1_yaw_rate = { column = "r", unit = "deg/s" }
imu2_yaw_rate = { column = "r", unit = "deg/s" }
wheel_speed_fl = { column = "wfl", unit = "km/h" }
wheel_speed_rl = { column = "nrl", unit = "rpm", at = "motor" }
steering_angle = { column = "d", unit = "deg" }
[reference]
vy = { column = "vy", unit = "km/h" }
)",
                                                 "fuzz-mapping.toml");
  return m;
}
const velest::app::CarConfig& car() {
  static const velest::app::CarConfig c = [] {
    auto r = velest::app::ConfigReader::from_file(velest::app::default_car_file());
    velest::app::CarConfig out = velest::app::read_car(r);
    if (!r.ok()) {
      std::abort();
    }
    return out;
  }();
  return c;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string& path = velest::test::fuzz_file(data, size, ".csv");
  try {
    const vi::ImportedDrive d = vi::import_csv(mapping(), car(), {path}, 200.0);
    for (std::size_t i = 1; i < d.frames.size(); ++i) {
      if (d.frames[i - 1].t_ns > d.frames[i].t_ns) {
        std::abort();
      }
    }
  } catch (const vi::ImportError&) {
  }
  return 0;
}
