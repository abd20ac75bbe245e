#include <string>

#include "velest/sim/dataset.hpp"
#include "velest/sim/drive.hpp"
#if VELEST_SIM_HAVE_CAN
#include "velest/sim/can_log.hpp"
#endif

namespace velest::sim {

std::size_t write_drive_files(const DriveResult& r, const std::string& dir) {
  const std::string base = dir + "/" + r.spec.name;
  write_truth_csv(r, base + ".truth.csv");
  std::size_t frames = 0;
#if VELEST_SIM_HAVE_CAN
  frames = write_candump(r.events, r.spec.t0_unix_s, base + ".log");
#else
  frames = r.events.size();
#endif
  write_meta(r, base + ".meta.toml", frames);
  return frames;
}

}  // namespace velest::sim
