// Whole-cycle cost of velest: the frames of one 5 ms cycle decoded and pushed,
// then zero-order hold, MKF, GRU and the encoding of the output frames — the
// sample drive (test/data/sim/sample.log) replayed cycle by cycle.
//   bench_cycle [--benchmark_filter=...]    (run from the source tree, or set VELEST_SOURCE_DIR)
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "velest/app/pipeline.hpp"
#include "velest/app/startup.hpp"
#include "velest/drivers/candump.hpp"

namespace {

namespace app = velest::app;
namespace drv = velest::drivers;
using velest::estimation::TimeNs;

std::string src(const std::string& rel) {
  const char* s = std::getenv("VELEST_SOURCE_DIR");
  return std::string{s != nullptr ? s : VELEST_BENCH_SOURCE_DIR} + "/" + rel;
}

const std::vector<drv::CandumpRecord>& frames() {
  static const std::vector<drv::CandumpRecord> f = [] {
    std::vector<drv::CandumpRecord> out;
    drv::CandumpReader r;
    if (!r.open(src("test/data/sim/sample.log").c_str())) {
      std::abort();
    }
    drv::CandumpRecord rec{};
    while (r.next(rec)) {
      out.push_back(rec);
    }
    return out;
  }();
  return f;
}

void run_cycles(benchmark::State& state, const char* policy, const char* precision) {
  app::StartupOptions o;
  o.policy = app::parse_policy(policy);
  o.precision = std::string{precision} == "fixed" ? app::GruPrecision::kFixed : app::GruPrecision::kFloat;
  if (std::string{policy} == "mkf") {
    o.weights = "";
  }
  static app::GruModel model;
  app::Startup s;
  if (!app::start_up(o, s, model).empty()) {
    state.SkipWithError("start-up failed");
    return;
  }
  const auto& f = frames();
  const TimeNs p = velest::estimation::kGridPeriodNs;
  const TimeNs t_first = (f.front().timestamp_ns + p - 1) / p * p;
  const TimeNs t_last = f.back().timestamp_ns;
  auto pipe = std::make_unique<app::Pipeline>(s.config, model, 0, 0);
  std::array<drv::CanFrame, app::kMaxCycleFrames> out{};
  std::size_t next = 0;
  TimeNs t = t_first;
  std::int64_t cycles = 0;
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores)
    if (t > t_last) {     // start the drive again
      state.PauseTiming();
      pipe = std::make_unique<app::Pipeline>(s.config, model, 0, 0);
      next = 0;
      t = t_first;
      state.ResumeTiming();
    }
    while (next < f.size() && f[next].timestamp_ns <= t) {
      pipe->on_frame(f[next].frame, f[next].timestamp_ns);
      ++next;
    }
    benchmark::DoNotOptimize(pipe->cycle(t, out));
    t += p;
    ++cycles;
  }
  state.counters["cycles"] = static_cast<double>(cycles);
}

void BM_Cycle_Mkf(benchmark::State& s) { run_cycles(s, "mkf", "float"); }
void BM_Cycle_MkfGruFloat(benchmark::State& s) { run_cycles(s, "gru_with_mkf_fallback", "float"); }
void BM_Cycle_MkfGruFixed(benchmark::State& s) { run_cycles(s, "gru_with_mkf_fallback", "fixed"); }

}  // namespace

BENCHMARK(BM_Cycle_Mkf);
BENCHMARK(BM_Cycle_MkfGruFloat);
BENCHMARK(BM_Cycle_MkfGruFixed);
BENCHMARK_MAIN();
