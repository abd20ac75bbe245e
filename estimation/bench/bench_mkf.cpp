// bench_mkf: cost of one 5 ms MKF step (predict + updates) on a synthetic
// steady-state cornering drive. "AllUpdates" makes every sensor fresh in every
// step (both IMUs, the wheel UKF, and in reference mode optical + GNSS): the
// worst case of the cyclic path. "Rates" uses the real sensor rates. "Paper" is [mkf] model = "paper",
// the others the default single-track model. Instructions per step:
//   valgrind --tool=callgrind --toggle-collect='*count_steps*' bench_mkf --count-steps=<paper|single_track> 4096
// (the "Rates" drive, baseline mode; tools/bench.sh divides by the steps).
#include <benchmark/benchmark.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>
#include <vector>

#include "velest/estimation/mkf.hpp"

namespace ve = velest::estimation;

namespace {

constexpr int kFrames = 4096;

std::vector<ve::ZohFrame> make_frames(bool every_sensor_fresh) {
  std::vector<ve::ZohFrame> frames(kFrames);
  const ve::VehicleGeometry g{};
  std::uint32_t lcg = 12345U;
  auto noise = [&lcg](double s) {
    lcg = lcg * 1664525U + 1013904223U;
    return s * (static_cast<double>(lcg >> 8) / 16777216.0 - 0.5);
  };
  for (int k = 0; k < kFrames; ++k) {
    ve::ZohFrame& f = frames[static_cast<std::size_t>(k)];
    const auto t = static_cast<ve::TimeNs>(k) * ve::kGridPeriodNs;
    f.t_ns = t;
    const double vx = 15.0;
    const double r = 0.8 * std::sin(0.5 * static_cast<double>(k) * 0.005);
    const double vy = 0.3 * r;
    auto mark = [&](auto& h, int period_steps) {
      const bool fresh = every_sensor_fresh || k % period_steps == 0;
      h.new_samples = fresh ? 1U : 0U;
      h.count = static_cast<std::uint32_t>(k + 1);
      h.age_ns = 0;
      h.sample_t_ns = t;
    };
    for (std::size_t i = 0; i < ve::kNumImus; ++i) {
      f.imu[i].value = {noise(0.3), vx * r + noise(0.3), r + noise(0.01)};
      mark(f.imu[i], i == 0 ? 1 : 2);
    }
    f.steering.value.delta_rad = r * g.wheelbase_m() / vx;
    mark(f.steering, 1);
    for (std::size_t i = 0; i < ve::kNumWheels; ++i) {
      const ve::Vec2 p = g.wheel_m[i];
      const double wx = vx - r * p.y;
      f.wheel[i].value = {wx / g.wheel_radius_m[i] + noise(0.2), 20.0 + noise(5.0)};
      mark(f.wheel[i], 2);
    }
    for (std::size_t i = 0; i < ve::kNumVelocitySources; ++i) {
      const ve::Vec2 p = g.velocity_sensor_m[i];
      f.velocity[i].value = {vx - r * p.y + noise(0.05), vy + r * p.x + noise(0.05)};
      mark(f.velocity[i], i == 0 ? 2 : 10);
    }
  }
  return frames;
}

void run(benchmark::State& state, ve::MkfMode mode, bool every_sensor_fresh,
         ve::MkfModel model = ve::MkfModel::kSingleTrack) {
  ve::MkfConfig cfg;
  cfg.mode = mode;
  cfg.model = model;
  cfg.bias.enabled = false;
  ve::MixedKalmanFilter mkf(cfg, ve::VehicleGeometry{});
  const std::vector<ve::ZohFrame> frames = make_frames(every_sensor_fresh);
  std::size_t k = 0;
  ve::TimeNs t0 = 0;
  for (auto _ : state) {
    ve::ZohFrame f = frames[k];
    f.t_ns += t0;
    mkf.step(f);
    benchmark::DoNotOptimize(mkf.estimate());
    if (++k == frames.size()) {
      k = 0;
      t0 += static_cast<ve::TimeNs>(kFrames) * ve::kGridPeriodNs;
    }
  }
  state.counters["wheel_updates"] = static_cast<double>(mkf.stats().update[4].applied);
}

void BM_MkfStep_Baseline_AllUpdates(benchmark::State& s) { run(s, ve::MkfMode::kBaseline, true); }
void BM_MkfStep_Reference_AllUpdates(benchmark::State& s) { run(s, ve::MkfMode::kReference, true); }
void BM_MkfStep_Baseline_Rates(benchmark::State& s) { run(s, ve::MkfMode::kBaseline, false); }
void BM_MkfStep_Reference_Rates(benchmark::State& s) { run(s, ve::MkfMode::kReference, false); }
void BM_MkfStep_Paper_Baseline_AllUpdates(benchmark::State& s) {
  run(s, ve::MkfMode::kBaseline, true, ve::MkfModel::kPaper);
}
void BM_MkfStep_Paper_Baseline_Rates(benchmark::State& s) {
  run(s, ve::MkfMode::kBaseline, false, ve::MkfModel::kPaper);
}

void BM_ZohPushTick(benchmark::State& state) {
  ve::ZeroOrderHold zoh;
  ve::TimeNs t = 0;
  for (auto _ : state) {
    t += ve::kGridPeriodNs;
    zoh.push(ve::ImuSample{t, ve::ImuId::kImu1, 0.1, 0.2, 0.3});
    zoh.push(ve::ImuSample{t, ve::ImuId::kImu2, 0.1, 0.2, 0.3});
    for (std::uint8_t w = 0; w < 4; ++w) {
      zoh.push(ve::WheelSample{t, static_cast<ve::Wheel>(w), 50.0, 10.0});
    }
    zoh.push(ve::SteeringSample{t, 0.05});
    benchmark::DoNotOptimize(zoh.tick(t));
  }
}

}  // namespace

// Not inlined, so that callgrind's --toggle-collect can count exactly the steps.
__attribute__((noinline)) void count_steps(ve::MixedKalmanFilter& mkf, const std::vector<ve::ZohFrame>& frames,
                                           std::size_t n) {
  for (std::size_t k = 0; k < n; ++k) {
    mkf.step(frames[k % frames.size()]);
  }
}

int main(int argc, char** argv) {
  if (argc == 3 && std::string_view{argv[1]}.starts_with("--count-steps=")) {
    const std::string_view which = std::string_view{argv[1]}.substr(14);
    if (which != "paper" && which != "single_track") {
      std::fputs("bench_mkf: --count-steps=paper|single_track <n>\n", stderr);
      return 2;
    }
    ve::MkfConfig cfg;
    cfg.model = which == "paper" ? ve::MkfModel::kPaper : ve::MkfModel::kSingleTrack;
    cfg.bias.enabled = false;
    ve::MixedKalmanFilter mkf(cfg, ve::VehicleGeometry{});
    const auto n = static_cast<std::size_t>(std::strtoul(argv[2], nullptr, 10));
    count_steps(mkf, make_frames(false), std::min<std::size_t>(n, kFrames));
    std::printf("%s: %zu steps, vy %.4f\n", std::string{which}.c_str(), std::min<std::size_t>(n, kFrames),
                mkf.estimate().vy_m_s);
    return 0;
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

BENCHMARK(BM_MkfStep_Baseline_AllUpdates);
BENCHMARK(BM_MkfStep_Reference_AllUpdates);
BENCHMARK(BM_MkfStep_Baseline_Rates);
BENCHMARK(BM_MkfStep_Reference_Rates);
BENCHMARK(BM_MkfStep_Paper_Baseline_AllUpdates);
BENCHMARK(BM_MkfStep_Paper_Baseline_Rates);
BENCHMARK(BM_ZohPushTick);
