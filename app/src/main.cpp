// velest: the ECU application. Until the application issue lands, this is a
// placeholder that says so and exits with an error code for anything but
// `--version` and `demo`.
#include <cstdio>
#include <cstring>

#include "velest/app/version.hpp"

int main(int argc, char** argv) {
  if (argc > 1 && std::strcmp(argv[1], "--version") == 0) {
    std::printf("velest %s\n", velest::app::kVersion);
    return 0;
  }
  std::printf(
      "velest %s: placeholder. The estimator pipeline (CAN in, MKF, GRU, CAN out) is not built yet;\n"
      "this binary only proves the build, install and test set-up work.\n",
      velest::app::kVersion);
  return (argc > 1 && std::strcmp(argv[1], "demo") == 0) ? 0 : 2;
}
