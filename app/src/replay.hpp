#pragma once
#include <string>

#include "velest/app/startup.hpp"

namespace velest::app {

struct ReplayOptions {
  StartupOptions startup;
  std::string log;
  std::string out;     ///< estimates CSV; empty: none
  std::string frames;  ///< velest's output frames as a candump log; empty: none
  std::string iface{"can0"};
  bool realtime{false};
  bool quiet{false};
};

int replay_command(const ReplayOptions& o);

}  // namespace velest::app
