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
#include <string>
#include <string_view>
#include <vector>

#include "velest/app/pipeline.hpp"
#include "velest/app/ring_feed.hpp"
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

// The sample drive as the receive thread hands it over: decoded, stamped.
const std::vector<drv::RxSample>& received() {
  static const std::vector<drv::RxSample> f = [] {
    std::vector<drv::RxSample> out;
    drv::CandumpReader r;
    if (!r.open(src("test/data/sim/sample.log").c_str())) {
      std::abort();
    }
    drv::Decoder dec;
    drv::CandumpRecord rec{};
    while (r.next(rec)) {
      const auto d = dec.decode(rec.frame);
      if (d.ok()) {
        drv::RxSample s;
        s.timestamp_ns = rec.timestamp_ns;
        s.counter = d.counter;
        s.message = d.message;
        out.push_back(s);
      }
    }
    return out;
  }();
  return f;
}

struct Loop {
  drv::SpscRing<drv::RxSample, 256> ring;
  std::unique_ptr<app::Pipeline> pipe;
  std::size_t next = 0;
  TimeNs t_first = 0;
  TimeNs t = 0;
  app::RingFeed feed{ring};
  std::array<drv::CanFrame, app::kMaxCycleFrames> out{};
  app::Startup s;

  bool start(const char* policy, const char* precision) {
    static app::GruModel model;  // tens of kB: static storage, as in velest run
    app::StartupOptions o;
    o.policy = app::parse_policy(policy);
    o.precision = std::string{precision} == "fixed" ? app::GruPrecision::kFixed : app::GruPrecision::kFloat;
    if (std::string{policy} == "mkf") {
      o.weights = "";
    }
    if (!app::start_up(o, s, model).empty()) {
      return false;
    }
    const TimeNs p = velest::estimation::kGridPeriodNs;
    t_first = (received().front().timestamp_ns + p - 1) / p * p;
    restart(model);
    return true;
  }
  void restart(app::GruModel& model) {
    pipe = std::make_unique<app::Pipeline>(s.config, model, 0, 0);
    next = 0;
    t = t_first;
  }
  [[nodiscard]] bool at_end() const { return next >= received().size(); }

  // One cycle of the loop thread (the receive thread's pushes included).
  std::size_t cycle() noexcept {
    const auto& f = received();
    while (next < f.size() && f[next].timestamp_ns <= t) {
      (void)ring.try_push(f[next++]);
    }
    (void)feed.feed_until(t, *pipe);
    const std::size_t n = pipe->cycle(t, out);
    t += velest::estimation::kGridPeriodNs;
    return n;
  }
};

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

// Exactly n cycles (at most the drive's 5000), for callgrind's --toggle-collect.
[[gnu::noinline]] std::size_t count_cycles(Loop& loop, std::size_t n) {
  std::size_t frames = 0;
  for (std::size_t i = 0; i < n && !loop.at_end(); ++i) {
    frames += loop.cycle();
  }
  return frames;
}

}  // namespace

BENCHMARK(BM_Cycle_Mkf);
BENCHMARK(BM_Cycle_MkfGruFloat);
BENCHMARK(BM_Cycle_MkfGruFixed);
BENCHMARK(BM_Cycle_FusedFloat);
BENCHMARK(BM_Cycle_FusedFixed);

int main(int argc, char** argv) {
  if (argc == 3 && std::string_view{argv[1]}.starts_with("--count-cycles=")) {
    const std::string_view which = std::string_view{argv[1]}.substr(15);
    const bool fused = which == "fused" || which == "fused_fixed";
    const char* policy = which == "mkf" ? "mkf" : fused ? "fused" : "gru_with_mkf_fallback";
    const char* precision = which == "fixed" || which == "fused_fixed" ? "fixed" : "float";
    auto loop = std::make_unique<Loop>();
    const bool known = which == "mkf" || which == "float" || which == "fixed" || fused;
    if (!known || !loop->start(policy, precision)) {
      std::fprintf(stderr, "bench_cycle: --count-cycles=mkf|float|fixed|fused|fused_fixed <n>\n");
      return 2;
    }
    const auto n = static_cast<std::size_t>(std::strtoul(argv[2], nullptr, 10));
    std::printf("%zu frames sent\n", count_cycles(*loop, n));
    return 0;
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
