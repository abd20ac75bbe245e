// Whole-cycle cost of `velest run`'s loop thread: the cycle's messages taken
// from the receive ring (RingFeed), zero-order hold, MKF, GRU, output
// selection and the encoding of the estimate and diagnostics frames, over the
// sample drive (test/data/sim/sample.log) replayed cycle by cycle. The receive
// thread's work (decode, push) is done beforehand; pushing a cycle's ~5
// messages into the ring (2 ns each) stays inside the timing.
//   bench_cycle [--benchmark_filter=...]    (run from the source tree, or set VELEST_SOURCE_DIR)
// Instructions per cycle, without the benchmark library (repeatable):
//   valgrind --tool=callgrind --toggle-collect='*count_cycles*' bench_cycle --count-cycles=<which> 5000
//   which: mkf, float, fixed, fused, fused_fixed
//   (float, fixed: gru_with_mkf_fallback; fused, fused_fixed: the default output, the network in the MKF)
//   (Ir / 5000; tools/bench.sh prints it)
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string_view>

#include "cycle_loop.hpp"

namespace {

using velest::bench_cycle::Loop;

void run_cycles(benchmark::State& state, const char* policy, const char* precision) {
  auto loop = std::make_unique<Loop>();
  if (!loop->start(policy, precision)) {
    state.SkipWithError("start-up failed");
    return;
  }
  std::int64_t cycles = 0;
  for (auto _ : state) {   // NOLINT(clang-analyzer-deadcode.DeadStores)
    if (loop->at_end()) {  // start the drive again
      state.PauseTiming();
      loop = std::make_unique<Loop>();
      (void)loop->start(policy, precision);
      state.ResumeTiming();
    }
    benchmark::DoNotOptimize(loop->cycle());
    ++cycles;
  }
  state.counters["cycles"] = static_cast<double>(cycles);
}

void BM_Cycle_Mkf(benchmark::State& s) { run_cycles(s, "mkf", "float"); }
void BM_Cycle_MkfGruFloat(benchmark::State& s) { run_cycles(s, "gru_with_mkf_fallback", "float"); }
void BM_Cycle_MkfGruFixed(benchmark::State& s) { run_cycles(s, "gru_with_mkf_fallback", "fixed"); }
void BM_Cycle_FusedFloat(benchmark::State& s) { run_cycles(s, "fused", "float"); }
void BM_Cycle_FusedFixed(benchmark::State& s) { run_cycles(s, "fused", "fixed"); }

}  // namespace

BENCHMARK(BM_Cycle_Mkf);
BENCHMARK(BM_Cycle_MkfGruFloat);
BENCHMARK(BM_Cycle_MkfGruFixed);
BENCHMARK(BM_Cycle_FusedFloat);
BENCHMARK(BM_Cycle_FusedFixed);

int main(int argc, char** argv) {
  if (argc == 3 && std::string_view{argv[1]}.starts_with("--count-cycles=")) {
    const char* policy = nullptr;
    const char* precision = nullptr;
    auto loop = std::make_unique<Loop>();
    if (!velest::bench_cycle::parse_which(std::string_view{argv[1]}.substr(15), policy, precision) ||
        !loop->start(policy, precision)) {
      std::fprintf(stderr, "bench_cycle: --count-cycles=mkf|float|fixed|fused|fused_fixed <n>\n");
      return 2;
    }
    const auto n = static_cast<std::size_t>(std::strtoul(argv[2], nullptr, 10));
    std::printf("%zu frames sent\n", velest::bench_cycle::count_cycles(*loop, n));
    return 0;
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
