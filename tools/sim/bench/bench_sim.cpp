// Simulation speed: seconds of driving per second of CPU time, one core.
// The issue asks for >= 200x real time (the 32 min standard dataset in < 15 s).
#include <benchmark/benchmark.h>

#include <filesystem>

#include "velest/sim/can_log.hpp"
#include "velest/sim/dataset.hpp"
#include "velest/sim/drive.hpp"

namespace {

using namespace velest::sim;

DriveSpec autocross(double duration_s) {
  DriveSpec d;
  d.name = "bench";
  d.track = TrackKind::kAutocross;
  d.track_seed = 3;
  d.surface = SurfaceKind::kBumpy;
  d.duration_s = duration_s;
  return d;
}

// Vehicle, driver and sensors (no files).
void BM_SimulateDrive(benchmark::State& state) {
  const DriveSpec d = autocross(60.0);
  double simulated = 0.0;
  while (state.KeepRunning()) {
    DriveResult r = run_drive(d);
    benchmark::DoNotOptimize(r.events.data());
    simulated += r.duration_s;
  }
  state.counters["realtime_x"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SimulateDrive)->Unit(benchmark::kMillisecond);

// Everything the dataset generator does per drive: simulate, write truth CSV,
// candump log (through the drivers' codecs) and meta file.
void BM_SimulateAndWriteDrive(benchmark::State& state) {
  const DriveSpec d = autocross(60.0);
  const std::string dir = (std::filesystem::temp_directory_path() / "velest_bench_sim").string();
  std::filesystem::create_directories(dir);
  double simulated = 0.0;
  while (state.KeepRunning()) {
    const DriveResult r = run_drive(d);
    benchmark::DoNotOptimize(write_drive_files(r, dir));
    simulated += r.duration_s;
  }
  std::filesystem::remove_all(dir);
  state.counters["realtime_x"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SimulateAndWriteDrive)->Unit(benchmark::kMillisecond);

// The whole standard dataset (1937.9 s of driving).
void BM_StandardDataset(benchmark::State& state) {
  const std::string dir = (std::filesystem::temp_directory_path() / "velest_bench_dataset").string();
  double simulated = 0.0;
  while (state.KeepRunning()) {
    const auto rows = generate_dataset(dir, 1, write_drive_files, false);
    for (const auto& r : rows) {
      simulated += r.duration_s;
    }
  }
  std::filesystem::remove_all(dir);
  state.counters["realtime_x"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_StandardDataset)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
