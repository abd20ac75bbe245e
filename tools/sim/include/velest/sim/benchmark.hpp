#pragma once
/// @file
/// velest's held-out benchmark (`velest-sim benchmark --out D`): a fixed set of drives in named
/// groups whose seeds (reserved_seeds.hpp: kBenchmarkDriveSeeds, kBenchmarkTrackSeeds), layouts and
/// car variations no training uses. `tools/eval/velest_eval.py benchmark` scores it per group.
///
/// Groups (kBenchmarkGroups), three drives of 60 s each, 18 minutes of driving in all:
///   nominal          the reference car, autocross at aggression 1.0-1.1, 22-34 C
///   competition      competition-style layouts (tight, technical), a randomised car
///   hot              a randomised car at 55-60 C ambient
///   high_aggression  a randomised car, aggression 1.25-1.3
///   wet_limit        wet surface at aggression 1.15-1.2, a randomised car
///   faults           a randomised car with an inverter (wheel speed + torque) dropout, an IMU2
///                    freeze, a steering dropout with a burst of frame loss
/// Every drive: a 2-4 s standstill at the start and 0.05 % frame loss, as in the dataset.

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "velest/sim/dataset.hpp"
#include "velest/sim/drive.hpp"

namespace velest::sim {

inline constexpr std::array<std::string_view, 6> kBenchmarkGroups{"nominal",         "competition", "hot",
                                                                  "high_aggression", "wet_limit",   "faults"};
/// The split name every benchmark drive's meta and manifest row carry.
inline constexpr std::string_view kBenchmarkSplit = "benchmark";

struct BenchmarkDrive {
  std::string group;
  DriveSpec spec;
};

/// The benchmark's drives, in manifest order (deterministic: the same on every call).
std::vector<BenchmarkDrive> benchmark_plan();

/// Runs the plan, writes every drive with `writer` and <dir>/manifest.csv (the dataset's columns
/// with `group` after `split`, and `track_seed`, `variation_seed`). Returns the manifest rows.
std::vector<ManifestRow> generate_benchmark(const std::string& dir, const DriveWriter& writer, bool verbose = true);

}  // namespace velest::sim
