#pragma once
/// @file
/// The seeds of velest's own held-out drives, in one place: no training, tuning or model
/// selection may use them. The dataset generator (generate_dataset, `velest-sim dataset`) refuses a
/// dataset seed in kReservedSeeds and any drive whose derived drive, track or variation seed falls
/// in it; `velest-sim reserved` prints the ranges, and tools/eval/heldout.sh takes its seeds from
/// there.
///
/// The standard dataset and tools/reproduce.sh derive every drive's seeds by hashing
/// (derive_seed(seed, 1000 + i) etc. from dataset seeds 1-9); the held-out drives use these plain
/// seeds.

#include <cstdint>
#include <string>

namespace velest::sim {

/// An inclusive range of seeds.
struct SeedRange {
  std::uint64_t first;
  std::uint64_t last;
  [[nodiscard]] constexpr bool contains(std::uint64_t s) const { return s >= first && s <= last; }
  [[nodiscard]] constexpr bool within(const SeedRange& o) const { return first >= o.first && last <= o.last; }
  [[nodiscard]] constexpr std::uint64_t size() const { return last - first + 1; }
};

/// Every held-out seed: drive (sensor, bump, variation) seeds and track seeds alike.
inline constexpr SeedRange kReservedSeeds{9100, 9299};
/// tools/eval/heldout.sh: 24 drives, seed first + i, autocross track seed kHeldOutTrackSeeds.first + i.
inline constexpr SeedRange kHeldOutDriveSeeds{9101, 9124};
inline constexpr SeedRange kHeldOutTrackSeeds{9201, 9224};
/// `velest-sim benchmark` (benchmark.hpp): drive i has seed first + i and track seed
/// kBenchmarkTrackSeeds.first + i; its car variation is drawn from its drive seed.
inline constexpr SeedRange kBenchmarkDriveSeeds{9131, 9199};
inline constexpr SeedRange kBenchmarkTrackSeeds{9231, 9299};

static_assert(kHeldOutDriveSeeds.within(kReservedSeeds) && kHeldOutTrackSeeds.within(kReservedSeeds));
static_assert(kBenchmarkDriveSeeds.within(kReservedSeeds) && kBenchmarkTrackSeeds.within(kReservedSeeds));
static_assert(kHeldOutDriveSeeds.last < kBenchmarkDriveSeeds.first &&
              kHeldOutTrackSeeds.last < kBenchmarkTrackSeeds.first);

[[nodiscard]] constexpr bool is_reserved_seed(std::uint64_t s) { return kReservedSeeds.contains(s); }

/// The error message for a reserved seed used where training data is made ("dataset seed", "drive
/// train_autox_flat's track seed"...).
inline std::string reserved_seed_message(const std::string& what, std::uint64_t s) {
  const auto range = [](const SeedRange& r) { return std::to_string(r.first) + "-" + std::to_string(r.last); };
  std::string set;
  if (kBenchmarkDriveSeeds.contains(s)) {
    set = "; it is one of the benchmark's drive seeds (" + range(kBenchmarkDriveSeeds) + ", velest-sim benchmark)";
  } else if (kBenchmarkTrackSeeds.contains(s)) {
    set = "; it is one of the benchmark's track seeds (" + range(kBenchmarkTrackSeeds) + ", velest-sim benchmark)";
  } else if (kHeldOutDriveSeeds.contains(s)) {
    set = "; it is one of the held-out drive seeds (" + range(kHeldOutDriveSeeds) + ", tools/eval/heldout.sh)";
  } else if (kHeldOutTrackSeeds.contains(s)) {
    set = "; it is one of the held-out track seeds (" + range(kHeldOutTrackSeeds) + ", tools/eval/heldout.sh)";
  }
  return what + " " + std::to_string(s) + " is reserved for velest's held-out drives and benchmark (seeds " +
         range(kReservedSeeds) + ", tools/sim/include/velest/sim/reserved_seeds.hpp): no training data may use it" +
         set;
}

}  // namespace velest::sim
