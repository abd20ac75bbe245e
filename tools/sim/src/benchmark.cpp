#include "velest/sim/benchmark.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "velest/sim/reserved_seeds.hpp"

namespace velest::sim {
namespace {

constexpr std::size_t kPerGroup = 3;
constexpr double kDuration_s = 60.0;
constexpr std::array<SurfaceKind, 3> kDrySurfaces{SurfaceKind::kFlat, SurfaceKind::kGravel, SurfaceKind::kBumpy};

/// The faults of the fault group's drive k (on top of the rare frame loss of every drive).
std::vector<Fault> group_faults(std::size_t k) {
  switch (k) {
    case 0:  // one dead inverter: no wheel speed or torque of the rear left wheel for 5 s
      return {{FaultKind::kDropout, static_cast<int>(Stream::kInverterRL), 20.0, 25.0, 1.0},
              {FaultKind::kDropout, static_cast<int>(Stream::kInverterFR), 40.0, 41.5, 1.0}};
    case 1:  // the paper's case: IMU2 frozen from 30 s on
      return {{FaultKind::kFreeze, static_cast<int>(Stream::kImu2), 30.0, 1e9, 1.0}};
    default:  // a steering dropout and a burst of frame loss on the whole bus
      return {{FaultKind::kDropout, static_cast<int>(Stream::kSteering), 25.0, 27.0, 1.0},
              {FaultKind::kFrameLoss, -1, 35.0, 45.0, 0.05}};
  }
}

}  // namespace

std::vector<BenchmarkDrive> benchmark_plan() {
  std::vector<BenchmarkDrive> plan;
  static_assert(kBenchmarkGroups.size() * kPerGroup <= kBenchmarkDriveSeeds.size());
  static_assert(kBenchmarkGroups.size() * kPerGroup <= kBenchmarkTrackSeeds.size());
  std::size_t i = 0;
  for (const std::string_view group : kBenchmarkGroups) {
    for (std::size_t k = 0; k < kPerGroup; ++k, ++i) {
      DriveSpec d;
      d.split = kBenchmarkSplit;
      d.seed = kBenchmarkDriveSeeds.first + i;
      d.track = TrackKind::kAutocross;
      d.track_seed = kBenchmarkTrackSeeds.first + i;
      Rng rng(derive_seed(d.seed, 0xBE7C));
      d.track_length_m = rng.uniform(300.0, 600.0);
      d.start_delay_s = rng.uniform(2.0, 4.0);
      d.duration_s = kDuration_s;
      d.t0_unix_s = kDefaultT0_unix_s + 3600.0 * static_cast<double>(100 + i);
      d.surface = kDrySurfaces[k % kDrySurfaces.size()];
      d.faults.push_back({FaultKind::kFrameLoss, -1, 0.0, 1e9, 0.0005});
      CarVariation v = sample_variation(d.seed);
      const double kd = static_cast<double>(k);
      if (group == "nominal") {
        d.ambient_C = 22.0 + 6.0 * kd;
        d.aggression = 1.0 + 0.05 * kd;
      } else {
        if (group == "competition") {
          // layouts by the Formula Student rules (make_fs_rules): hairpins, slaloms, chicanes
          d.track = TrackKind::kFsRules;
          d.track_length_m = 300.0 + 60.0 * kd;
          v.aggression = 1.1;
        } else if (group == "hot") {
          v.ambient_C = 55.0 + 2.5 * kd;
          v.tyre_temp_C = std::max(v.tyre_temp_C, v.ambient_C);
          v.aggression = 1.05;
        } else if (group == "high_aggression") {
          v.aggression = 1.25 + 0.025 * kd;
        } else if (group == "wet_limit") {
          d.surface = SurfaceKind::kWet;
          v.aggression = k == 0 ? 1.15 : 1.2;
        } else if (group == "faults") {
          v.aggression = 1.05;
          const std::vector<Fault> f = group_faults(k);
          d.faults.insert(d.faults.end(), f.begin(), f.end());
        }
        d = with_variation(d, v);
      }
      d.name = "bench_" + std::string(group) + "_" + std::to_string(k + 1);
      plan.push_back({std::string(group), d});
    }
  }
  return plan;
}

std::vector<ManifestRow> generate_benchmark(const std::string& dir, const DriveWriter& writer, bool verbose) {
  std::filesystem::create_directories(dir);
  std::vector<ManifestRow> rows;
  for (const BenchmarkDrive& b : benchmark_plan()) {
    const DriveResult r = run_drive(b.spec);
    rows.push_back(manifest_row(r, writer(r, dir)));
    rows.back().group = b.group;
    if (verbose) {
      std::printf("%-28s %-16s %-6s %6.2f s  %4.1f C  aggression %.2f  peak %.2f g  rear slip %.1f deg\n",
                  r.spec.name.c_str(), b.group.c_str(), rows.back().surface.c_str(), r.duration_s, r.spec.ambient_C,
                  r.spec.aggression, rows.back().peak_ay_g, rows.back().peak_beta_rear_deg);
    }
  }
  const std::string mpath = dir + "/manifest.csv";
  std::FILE* m = std::fopen(mpath.c_str(), "wb");
  if (m == nullptr) {
    throw std::runtime_error("cannot write " + mpath);
  }
  std::fprintf(m,
               "# velest-sim benchmark: held-out drives (tools/sim/include/velest/sim/benchmark.hpp); seeds %llu-%llu "
               "reserved (reserved_seeds.hpp)\n",
               static_cast<unsigned long long>(kReservedSeeds.first),
               static_cast<unsigned long long>(kReservedSeeds.last));
  std::fprintf(m,
               "drive,split,group,surface,track,duration_s,ambient_C,aggression,seed,track_seed,variation_seed,frames,"
               "peak_ay_g,peak_beta_rear_deg,faults\n");
  for (const ManifestRow& r : rows) {
    std::fprintf(m, "%s,%s,%s,%s,%s,%.3f,%.1f,%.3f,%llu,%llu,%llu,%zu,%.3f,%.2f,%s\n", r.drive.c_str(), r.split.c_str(),
                 r.group.c_str(), r.surface.c_str(), r.track.c_str(), r.duration_s, r.ambient_C, r.aggression,
                 static_cast<unsigned long long>(r.seed), static_cast<unsigned long long>(r.track_seed),
                 static_cast<unsigned long long>(r.variation_seed), r.frames, r.peak_ay_g, r.peak_beta_rear_deg,
                 r.faults.c_str());
  }
  if (std::fclose(m) != 0) {
    throw std::runtime_error("write failed: " + mpath);
  }
  return rows;
}

}  // namespace velest::sim
