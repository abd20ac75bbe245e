// libFuzzer target: arbitrary bytes as a track CSV for the simulator
// (sim::load_track_csv: x,y[,w_left,w_right] centreline points, open or
// closed). Oracle: no crash or sanitizer report, and no exception but
// std::runtime_error or std::invalid_argument (a degenerate track); a track
// that loads has a finite positive length and finite geometry along it.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>

#include "fuzz_file.hpp"
#include "velest/sim/track.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string& path = velest::test::fuzz_file(data, size, ".track.csv");
  try {
    const velest::sim::Track t = velest::sim::load_track_csv(path, size > 0 ? data[0] % 3 - 1 : -1);
    if (!(std::isfinite(t.length_m()) && t.length_m() > 0.0) || !std::isfinite(t.max_abs_curvature())) {
      std::abort();
    }
  } catch (const std::runtime_error&) {
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
