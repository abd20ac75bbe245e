#include "run.hpp"

#include <cstdio>

namespace velest::app {

int run_command(const RunOptions& o) {
  (void)o;
  std::fprintf(stderr, "velest run: the SocketCAN loop is not wired yet\n");
  return 1;
}

}  // namespace velest::app
