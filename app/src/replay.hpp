#pragma once
#include <cstdint>
#include <optional>
#include <string>

#include "velest/app/startup.hpp"

namespace velest::app {

struct ReplayOptions {
  StartupOptions startup;
  std::string log;
  std::string out;     ///< estimates CSV; empty: none
  std::string frames;  ///< velest's output frames as a candump log; empty: none
  std::string iface{"can0"};
  std::optional<std::int64_t> t0_ns;  ///< first grid instant (log time); default: after the first frame
  bool realtime{false};
  std::string histfile;  ///< with realtime: wake-up latency histogram (cyclictest format) on exit
  /// Only these grid instants get a cycle (one per line, seconds of log time, e.g. the instants a
  /// `velest run` capture shows it ran, skipped periods left out); frames wait for the next one,
  /// as in the run. Empty: every instant.
  std::string cycles_at;
  bool quiet{false};
};

int replay_command(const ReplayOptions& o);

}  // namespace velest::app
