// Instructions per cycle of `velest run`'s loop thread without a benchmark
// library, so that the cross builds have it too (cycle_loop.hpp has what a
// cycle is): start-up, then N cycles of the sample drive.
//   valgrind --tool=callgrind --toggle-collect='*count_cycles*' count_cycle <which> N    (Ir / N)
// Under qemu-user (ARM builds), run N and 0 cycles and difference the executed
// instructions: the start-up (configuration, weights, the drive's decoding) cancels
// (tools/bench.sh, tools/qemu_icount.py).
//   which: mkf, float, fixed, fused, fused_fixed; N at most 5000 (the drive's length)
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string_view>

#include "cycle_loop.hpp"

int main(int argc, char** argv) {
  namespace bc = velest::bench_cycle;
  const char* policy = nullptr;
  const char* precision = nullptr;
  char* end = nullptr;
  const std::size_t n = argc == 3 ? static_cast<std::size_t>(std::strtoul(argv[2], &end, 10)) : 0;
  if (argc != 3 || end == argv[2] || *end != '\0' || !bc::parse_which(argv[1], policy, precision)) {
    std::fprintf(stderr, "usage: count_cycle mkf|float|fixed|fused|fused_fixed CYCLES\n");
    return 2;
  }
  auto loop = std::make_unique<bc::Loop>();
  if (!loop->start(policy, precision)) {
    std::fprintf(stderr, "count_cycle: start-up failed (run from the source tree, or set VELEST_SOURCE_DIR)\n");
    return 1;
  }
  const std::size_t frames = bc::count_cycles(*loop, n);
  std::printf("%zu frames sent in %zu cycles\n", frames, n);
  return 0;
}
