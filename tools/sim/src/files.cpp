#include <string>

#include "velest/sim/can_log.hpp"
#include "velest/sim/dataset.hpp"
#include "velest/sim/drive.hpp"

namespace velest::sim {

std::size_t write_drive_files(const DriveResult& r, const std::string& dir) {
  const std::string base = dir + "/" + r.spec.name;
  write_truth_csv(r, base + ".truth.csv");
  const std::size_t frames = write_candump(r.events, r.spec.t0_unix_s, base + ".log");
  write_meta(r, base + ".meta.toml", frames);
  return frames;
}

}  // namespace velest::sim
