#pragma once
#include <cstdint>
#include <string>

#include "velest/app/startup.hpp"

namespace velest::app {

struct RunOptions {
  StartupOptions startup;
  std::string can;              ///< empty: [can].interface of the configuration
  std::uint64_t max_cycles{0};  ///< 0: until SIGINT/SIGTERM
  std::string histfile;         ///< wake-up latency histogram (cyclictest format) on exit; empty: none
  bool quiet{false};
};

int run_command(const RunOptions& o);

}  // namespace velest::app
