// Google Benchmarks of the CAN layer: decode, encode, SPSC ring push/pop,
// candump line parse/format.
//   bench_drivers                         Google Benchmark timings
//   bench_drivers --ops=<name>:<n>        runs <n> operations only (for callgrind:
//                                         instructions per op = (Ir(n) - Ir(0)) / n)
#include <benchmark/benchmark.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string_view>
#include <thread>

#include "velest/drivers/candump.hpp"
#include "velest/drivers/codec.hpp"
#include "velest/drivers/spsc_ring.hpp"

using namespace velest::drivers;

namespace {

// One of every input frame of the database, with valid counters and CRCs.
std::array<CanFrame, 16> mixed_frames() {
  std::array<CanFrame, 16> f{};
  Encoder enc;
  std::size_t i = 0;
  f[i++] = enc.encode(Imu1{.ax_mps2 = 1.0F, .ay_mps2 = 2.0F, .yaw_rate_radps = 0.3F});
  f[i++] = enc.encode(Imu2{.ax_mps2 = 1.0F, .ay_mps2 = 2.0F, .yaw_rate_radps = 0.3F});
  for (std::uint8_t w = 0; w < 4; ++w) {
    f[i++] = enc.encode(Inverter{.instance = w, .motor_speed_rpm = 9000.0F, .motor_torque_nm = 12.0F});
  }
  f[i++] = enc.encode(Steering{.road_wheel_angle_rad = 0.1F});
  f[i++] = enc.encode(OpticalVelocity{.vx_mps = 20.0F, .vy_mps = 1.0F, .quality_pct = 90.0F});
  f[i++] = enc.encode(GnssVelocity{.vx_mps = 20.0F, .num_satellites = 12});
  f[i++] = enc.encode(EstimateVelocity{.vx_mps = 20.0F, .vx_valid = true});
  f[i++] = enc.encode(EstimateAcceleration{.ax_mps2 = 1.0F, .source = EstimatorSource::kGru});
  f[i++] = enc.encode(EstimateStd{.vx_std_mps = 0.1F});
  f[i++] = enc.encode(DiagTiming{});
  f[i++] = enc.encode(DiagStatus{});
  f[i++] = enc.encode(DiagIdent{});
  f[i++] = f[0];
  return f;
}

// Frames of one message with consecutive counters, so that every decode is accepted.
std::array<CanFrame, 16> imu1_sequence() {
  std::array<CanFrame, 16> f{};
  for (std::size_t i = 0; i < f.size(); ++i) {
    f[i] = encode(Imu1{.ax_mps2 = 0.1F * float(i), .ay_mps2 = -1.0F, .yaw_rate_radps = 0.5F}, std::uint8_t(i));
  }
  return f;
}

void BM_DecodeImu1(benchmark::State& state) {
  const auto frames = imu1_sequence();
  Decoder dec;
  std::size_t i = 0;
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores)
    DecodeResult r = dec.decode(frames[i++ & 15U]);
    benchmark::DoNotOptimize(r);
  }
  if (dec.total_errors() != 0) {
    state.SkipWithError("decode errors");
  }
}
BENCHMARK(BM_DecodeImu1);

void BM_DecodeMixed(benchmark::State& state) {
  const auto frames = mixed_frames();
  Decoder dec{default_layout(), 15};  // the repeated frames are counter steps, accept them
  std::size_t i = 0;
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores)
    DecodeResult r = dec.decode(frames[i++ & 15U]);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_DecodeMixed);

void BM_EncodeImu1(benchmark::State& state) {
  Imu1 m{.ax_mps2 = 1.0F, .ay_mps2 = 2.0F, .yaw_rate_radps = 0.3F};
  std::uint8_t c = 0;
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores)
    benchmark::DoNotOptimize(m);
    CanFrame f = encode(m, c++);
    benchmark::DoNotOptimize(f);
  }
}
BENCHMARK(BM_EncodeImu1);

void BM_EncodeEstimateCycle(benchmark::State& state) {  // velest's three 200 Hz output frames
  Encoder enc;
  EstimateVelocity v{.vx_mps = 20.0F, .vy_mps = 0.5F, .yaw_rate_radps = 0.2F, .vx_valid = true};
  EstimateAcceleration a{.ax_mps2 = 1.0F, .ay_mps2 = 9.0F, .source = EstimatorSource::kFused};
  EstimateStd s{.vx_std_mps = 0.1F, .vy_std_mps = 0.2F};
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores)
    benchmark::DoNotOptimize(v);
    CanFrame f0 = enc.encode(v);
    CanFrame f1 = enc.encode(a);
    CanFrame f2 = enc.encode(s);
    benchmark::DoNotOptimize(f0);
    benchmark::DoNotOptimize(f1);
    benchmark::DoNotOptimize(f2);
  }
}
BENCHMARK(BM_EncodeEstimateCycle);

SpscRing<CanFrame, 1024> g_ring;

void BM_RingPushPop(benchmark::State& state) {  // one thread: push then pop a 16-byte frame
  CanFrame f{};
  CanFrame out{};
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores)
    benchmark::DoNotOptimize(g_ring.try_push(f));
    benchmark::DoNotOptimize(g_ring.try_pop(out));
    f.id++;
  }
}
BENCHMARK(BM_RingPushPop);

void BM_RingCrossThread(benchmark::State& state) {  // producer here, consumer on another core
  std::atomic<bool> stop{false};
  std::thread consumer([&] {
    CanFrame out{};
    while (!stop.load(std::memory_order_relaxed)) {
      while (g_ring.try_pop(out)) {
      }
    }
  });
  CanFrame f{};
  std::uint64_t full = 0;
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores)
    while (!g_ring.try_push(f)) {
      ++full;
    }
    f.id++;
  }
  stop = true;
  consumer.join();
  CanFrame out{};
  while (g_ring.try_pop(out)) {
  }
  state.counters["full_retries"] = static_cast<double>(full);
}
BENCHMARK(BM_RingCrossThread)->UseRealTime();

void BM_CandumpParse(benchmark::State& state) {
  const std::string_view line = "(1436509052.249713) can0 123#DEADBEEF00112233\n";
  CandumpRecord r;
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores)
    benchmark::DoNotOptimize(parse_candump_line(line, r));
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_CandumpParse);

void BM_CandumpFormat(benchmark::State& state) {
  const CanFrame f = encode(Imu1{.ax_mps2 = 1.0F}, 3);
  std::array<char, 64> buf{};
  std::int64_t t = 1436509052249713000LL;
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores)
    benchmark::DoNotOptimize(format_candump_line(t, "can0", f, buf.data(), buf.size()));
    t += 5000;
  }
}
BENCHMARK(BM_CandumpFormat);

// --ops=<name>:<n>: exactly n operations, no benchmark framework, for callgrind.
int run_ops(std::string_view spec) {
  const std::size_t colon = spec.find(':');
  const std::string_view name = spec.substr(0, colon);
  const long n = colon == std::string_view::npos ? 0 : std::atol(spec.substr(colon + 1).data());
  const auto imu = imu1_sequence();
  const auto mixed = mixed_frames();
  Decoder dec{default_layout(), 15};
  Encoder enc;
  CanFrame out{};
  CandumpRecord rec;
  std::array<char, 64> buf{};
  std::uint64_t sink = 0;
  // one loop per operation, so that the dispatch is not counted
  const auto loop = [n](auto&& body) {
    for (long i = 0; i < n; ++i) {
      body(static_cast<std::size_t>(i) & 15U, i);
    }
  };
  if (name == "decode_imu1") {
    loop([&](std::size_t k, long) { sink += dec.decode(imu[k]).ok() ? 1U : 0U; });
  } else if (name == "decode_mixed") {
    loop([&](std::size_t k, long) { sink += dec.decode(mixed[k]).ok() ? 1U : 0U; });
  } else if (name == "encode_imu1") {
    loop([&](std::size_t k, long) { sink += encode(Imu1{.ax_mps2 = float(k)}, std::uint8_t(k)).data[7]; });
  } else if (name == "encode_estimate_cycle") {
    loop([&](std::size_t k, long) {
      sink += std::uint64_t{enc.encode(EstimateVelocity{.vx_mps = float(k)}).data[7]} +
              enc.encode(EstimateAcceleration{}).data[7] + enc.encode(EstimateStd{}).data[7];
    });
  } else if (name == "ring_push_pop") {
    loop([&](std::size_t k, long) {
      out.id = std::uint32_t(k);
      sink += g_ring.try_push(out) ? 1U : 0U;
      sink += g_ring.try_pop(out) ? 1U : 0U;
    });
  } else if (name == "candump_parse") {
    loop([&](std::size_t, long) {
      sink +=
          parse_candump_line("(1436509052.249713) can0 123#DEADBEEF00112233\n", rec) == CandumpError::kNone ? 1U : 0U;
    });
  } else if (name == "candump_format") {
    loop([&](std::size_t k, long i) {
      sink += format_candump_line(1436509052249713000LL + i, "can0", imu[k], buf.data(), buf.size());
    });
  } else {
    std::fprintf(stderr, "unknown op %.*s\n", static_cast<int>(name.size()), name.data());
    return 2;
  }
  std::printf("%.*s x %ld: sink %llu\n", static_cast<int>(name.size()), name.data(), n,
              static_cast<unsigned long long>(sink));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::strncmp(argv[i], "--ops=", 6) == 0) {
      return run_ops(argv[i] + 6);
    }
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) {
    return 1;
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
