#pragma once
/// @file
/// The standard dataset: drives that mirror Table I of Srinivasan et al. (RA-L 2020):
/// training 22 min 28.440 s (11 drives), testing 5 min 8.485 s (3), validation
/// 4 min 40.990 s (4); flat 35 %, gravel 29 %, bumpy 27 %, wet 9 % of the total
/// time; 20-60 degC; launches, skidpad, high-slip cornering, and the paper's
/// IMU2 freeze in the test split. Deterministic in the seed.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "velest/sim/drive.hpp"

namespace velest::sim {

struct SplitTarget {
  std::string_view name;
  double duration_s;
};
/// Table I of the paper.
inline constexpr std::array<SplitTarget, 3> kPaperSplits{{
    {"train", 1348.440},
    {"test", 308.485},
    {"validation", 280.990},
}};
/// Surface shares of the whole dataset [paper]: flat, gravel, bumpy, wet.
inline constexpr std::array<double, kSurfaceKinds> kPaperSurfaceShares{0.35, 0.29, 0.27, 0.09};

/// A planned drive: `fill` drives (closed tracks) get their duration so that every
/// split and surface reaches its target after the open-track drives have run.
struct PlannedDrive {
  DriveSpec spec;
  bool fill = false;
};

/// How a dataset differs from the standard one (the defaults: the standard dataset, byte for byte).
struct PlanOptions {
  /// Every drive gets a randomised car and sensors (variation.hpp) drawn from the seed, with its
  /// ambient temperature and aggression; without it the drives are the reference car's.
  bool randomise = false;
  /// Every second autocross drive (the 2nd, 4th, ... of the plan's autocross drives) runs on a
  /// layout by the Formula Student rules (TrackKind::kFsRules, 300-420 m) instead of a procedural
  /// one: the tight hairpins, slaloms and slow technical sections of real events.
  bool fs_rules_layouts = false;
};

/// The plan of the standard dataset for `seed` (durations of fill drives unset).
std::vector<PlannedDrive> standard_plan(std::uint64_t seed, PlanOptions options = {});

/// Throws std::invalid_argument (reserved_seed_message) when `seed` or a seed of a drive of its
/// plan is one of the reserved held-out seeds (reserved_seeds.hpp).
void check_not_reserved(std::uint64_t seed, const std::vector<PlannedDrive>& plan);

/// Adds the scenario faults of the standard dataset's drive `d` (by its name, in shares of its
/// duration, which must be set) to the rare frame loss every drive has: the training split has a front
/// and a rear inverter dropout (wheel speed and torque), a steering dropout, an IMU freeze, an IMU
/// checksum burst and a burst of frame loss on the whole bus; the test split the paper's IMU2 freeze
/// and a rear inverter dropout; the validation split a steering dropout.
void add_scenario_faults(DriveSpec& d);

struct ManifestRow {
  std::string drive, split, surface, track;
  double duration_s, ambient_C, aggression;
  std::uint64_t seed;
  std::string faults;
  std::size_t frames;
  double peak_ay_g, peak_beta_rear_deg;
  std::string group;                 ///< the benchmark's group ("" in the dataset)
  std::uint64_t track_seed = 0;      ///< autocross layouts (0: a fixed track)
  std::uint64_t variation_seed = 0;  ///< the randomised car's (0: the reference car)
};

/// The manifest row of a finished drive.
ManifestRow manifest_row(const DriveResult& r, std::size_t frames);

/// Writes a drive's files to <dir>/<name>.{truth.csv,log,meta.toml}; returns the frame count.
using DriveWriter = std::function<std::size_t(const DriveResult&, const std::string& dir)>;

/// Runs the plan (fill durations computed from the split/surface targets), writes every
/// drive with `writer` and <dir>/manifest.csv. Returns the manifest rows.
std::vector<ManifestRow> generate_dataset(const std::string& dir, std::uint64_t seed, const DriveWriter& writer,
                                          bool verbose = true, PlanOptions options = {});

/// Writes the truth CSV, the meta file and (when the CAN layer is built in) the candump log.
std::size_t write_drive_files(const DriveResult& r, const std::string& dir);

}  // namespace velest::sim
