#include "velest/sim/dataset.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <stdexcept>

#include "velest/sim/reserved_seeds.hpp"

namespace velest::sim {
namespace {

struct Entry {
  const char* name;
  const char* split;
  TrackKind track;
  SurfaceKind surface;
  double ambient_C;
  double aggression;
  bool fill;
};

// Drives of the standard dataset. Wet is in training and validation only (the test
// split has three drives); the surface targets are set so that the whole dataset
// has the paper's shares.
constexpr std::array<Entry, 18> kPlan{{
    {"train_accel_flat", "train", TrackKind::kAcceleration, SurfaceKind::kFlat, 22.0, 1.0, false},
    {"train_skidpad_flat", "train", TrackKind::kSkidpad, SurfaceKind::kFlat, 30.0, 1.0, false},
    {"train_autox_flat", "train", TrackKind::kAutocross, SurfaceKind::kFlat, 27.0, 1.0, true},
    {"train_autox_flat_highslip", "train", TrackKind::kAutocross, SurfaceKind::kFlat, 47.0, kHighSlipAggression, true},
    {"train_accel_gravel", "train", TrackKind::kAcceleration, SurfaceKind::kGravel, 35.0, 1.0, false},
    {"train_autox_gravel", "train", TrackKind::kAutocross, SurfaceKind::kGravel, 24.0, 1.0, true},
    {"train_autox_gravel_highslip", "train", TrackKind::kAutocross, SurfaceKind::kGravel, 53.0, kHighSlipAggression,
     true},
    {"train_skidpad_bumpy", "train", TrackKind::kSkidpad, SurfaceKind::kBumpy, 41.0, 1.0, false},
    {"train_autox_bumpy", "train", TrackKind::kAutocross, SurfaceKind::kBumpy, 33.0, 1.0, true},
    {"train_autox_bumpy_highslip", "train", TrackKind::kAutocross, SurfaceKind::kBumpy, 58.0, kHighSlipAggression,
     true},
    {"train_autox_wet", "train", TrackKind::kAutocross, SurfaceKind::kWet, 20.0, 1.0, true},
    {"test_autox_flat_imu2freeze", "test", TrackKind::kAutocross, SurfaceKind::kFlat, 44.0, kHighSlipAggression, true},
    {"test_autox_gravel", "test", TrackKind::kAutocross, SurfaceKind::kGravel, 38.0, 1.05, true},
    {"test_autox_bumpy_wsdropout", "test", TrackKind::kAutocross, SurfaceKind::kBumpy, 26.0, 1.08, true},
    {"validation_autox_flat", "validation", TrackKind::kAutocross, SurfaceKind::kFlat, 31.0, 1.05, true},
    {"validation_autox_gravel", "validation", TrackKind::kAutocross, SurfaceKind::kGravel, 45.0, 1.0, true},
    {"validation_autox_bumpy", "validation", TrackKind::kAutocross, SurfaceKind::kBumpy, 50.0, 1.1, true},
    {"validation_autox_wet", "validation", TrackKind::kAutocross, SurfaceKind::kWet, 23.0, 1.0, true},
}};

double split_target(std::string_view split) {
  for (const auto& s : kPaperSplits) {
    if (s.name == split) {
      return s.duration_s;
    }
  }
  throw std::invalid_argument("unknown split");
}

/// Surface share within a split such that the whole dataset has kPaperSurfaceShares:
/// the test split has no wet drive, so its time goes to the other surfaces in
/// proportion, and training/validation carry the wet time.
double surface_share(std::string_view split, SurfaceKind s) {
  const double total = kPaperSplits[0].duration_s + kPaperSplits[1].duration_s + kPaperSplits[2].duration_s;
  const double test = kPaperSplits[1].duration_s;
  const auto i = static_cast<std::size_t>(s);
  const double wet = kPaperSurfaceShares[3];
  const double test_share = s == SurfaceKind::kWet ? 0.0 : kPaperSurfaceShares[i] / (1.0 - wet);
  if (split == "test") {
    return test_share;
  }
  return (kPaperSurfaceShares[i] * total - test_share * test) / (total - test);
}

}  // namespace

std::vector<PlannedDrive> standard_plan(std::uint64_t seed, PlanOptions options) {
  std::vector<PlannedDrive> plan;
  std::size_t autocross = 0;
  for (std::size_t i = 0; i < kPlan.size(); ++i) {
    const Entry& e = kPlan[i];
    PlannedDrive p;
    p.fill = e.fill;
    DriveSpec& d = p.spec;
    d.name = e.name;
    d.split = e.split;
    d.track = e.track;
    d.surface = e.surface;
    d.ambient_C = e.ambient_C;
    d.aggression = e.aggression;
    d.seed = derive_seed(seed, 1000 + i);
    d.track_seed = derive_seed(seed, 2000 + i);
    Rng rng(derive_seed(seed, 3000 + i));
    d.track_length_m = rng.uniform(300.0, 650.0);
    d.start_delay_s = rng.uniform(2.0, 4.0);
    d.duration_s = e.fill ? 0.0 : 60.0;
    d.t0_unix_s = kDefaultT0_unix_s + 3600.0 * static_cast<double>(i);
    // every drive: rare frame loss on the bus
    d.faults.push_back({FaultKind::kFrameLoss, -1, 0.0, 1e9, 0.0005});
    if (d.track == TrackKind::kAutocross && options.fs_rules_layouts && autocross++ % 2 == 1) {
      // the benchmark's competition layouts' length range, from the same draw
      d.track = TrackKind::kFsRules;
      d.track_length_m = 300.0 + (d.track_length_m - 300.0) * (120.0 / 350.0);
    }
    if (options.randomise) {
      d = with_variation(d, sample_variation(derive_seed(seed, 4000 + i)));
    }
    p.spec = d;
    plan.push_back(p);
  }
  return plan;
}

void check_not_reserved(std::uint64_t seed, const std::vector<PlannedDrive>& plan) {
  if (is_reserved_seed(seed)) {
    throw std::invalid_argument(reserved_seed_message("dataset seed", seed));
  }
  for (const PlannedDrive& p : plan) {
    if (const auto why = reserved_seed_in(p.spec)) {
      throw std::invalid_argument(*why);
    }
  }
}

ManifestRow manifest_row(const DriveResult& r, std::size_t frames) {
  std::string faults;
  for (const Fault& f : r.faults) {
    if (!faults.empty()) {
      faults += ';';
    }
    faults += fault_label(f);
  }
  ManifestRow row{r.spec.name,
                  r.spec.split,
                  std::string(surface(r.spec.surface).name),
                  r.track_name,
                  r.duration_s,
                  r.spec.ambient_C,
                  r.spec.aggression,
                  r.spec.seed,
                  faults,
                  frames,
                  r.peak_ay_m_s2 / kGravity_m_s2,
                  r.peak_beta_rear_rad * 180.0 / 3.141592653589793,
                  "",
                  uses_track_seed(r.spec.track) ? r.spec.track_seed : 0,
                  r.spec.variation ? r.spec.variation->seed : 0};
  return row;
}

void add_scenario_faults(DriveSpec& d) {
  const double T = d.duration_s;
  const auto on = [](Stream s) { return static_cast<int>(s); };
  if (d.name == "test_autox_flat_imu2freeze") {
    d.faults.push_back({FaultKind::kFreeze, on(Stream::kImu2), std::round(0.6 * T), 1e9, 1.0});
  } else if (d.name == "test_autox_bumpy_wsdropout") {
    d.faults.push_back({FaultKind::kDropout, on(Stream::kInverterRL), 0.4 * T, 0.4 * T + 3.0, 1.0});
    d.faults.push_back({FaultKind::kChecksumBurst, -1, 0.7 * T, 0.7 * T + 0.2, 0.5});
  } else if (d.name == "train_autox_bumpy") {
    d.faults.push_back({FaultKind::kDropout, on(Stream::kInverterFR), 0.5 * T, 0.5 * T + 2.0, 1.0});
    d.faults.push_back({FaultKind::kChecksumBurst, on(Stream::kImu1), 0.3 * T, 0.3 * T + 0.3, 0.6});
  } else if (d.name == "train_autox_gravel_highslip") {
    d.faults.push_back({FaultKind::kFreeze, on(Stream::kImu2), 0.8 * T, 1e9, 1.0});
  } else if (d.name == "train_autox_flat") {
    // a rear inverter silent (its wheel speed and torque: the app's axle-partner substitute, as the
    // front one of train_autox_bumpy), then the steering angle
    d.faults.push_back({FaultKind::kDropout, on(Stream::kInverterRL), 0.3 * T, 0.3 * T + 3.0, 1.0});
    d.faults.push_back({FaultKind::kDropout, on(Stream::kSteering), 0.6 * T, 0.6 * T + 0.5, 1.0});
  } else if (d.name == "train_autox_wet") {
    d.faults.push_back({FaultKind::kFrameLoss, -1, 0.5 * T, 0.5 * T + 1.0, 0.2});  // a burst on the whole bus
  } else if (d.name == "validation_autox_bumpy") {
    d.faults.push_back({FaultKind::kDropout, on(Stream::kSteering), 0.5 * T, 0.5 * T + 0.5, 1.0});
  }
}

std::vector<ManifestRow> generate_dataset(const std::string& dir, std::uint64_t seed, const DriveWriter& writer,
                                          bool verbose, PlanOptions options) {
  std::vector<PlannedDrive> plan = standard_plan(seed, options);
  check_not_reserved(seed, plan);
  std::filesystem::create_directories(dir);
  std::vector<DriveResult> done(plan.size());
  // 1. open-track drives (their length is set by the track)
  std::map<std::pair<std::string, int>, double> used;
  for (std::size_t i = 0; i < plan.size(); ++i) {
    if (!plan[i].fill) {
      done[i] = run_drive(plan[i].spec);
      used[{plan[i].spec.split, static_cast<int>(plan[i].spec.surface)}] += done[i].duration_s;
    }
  }
  // 2. fill drives share what is left of their split's surface target
  std::map<std::pair<std::string, int>, int> fills;
  for (const auto& p : plan) {
    if (p.fill) {
      ++fills[{p.spec.split, static_cast<int>(p.spec.surface)}];
    }
  }
  for (std::size_t i = 0; i < plan.size(); ++i) {
    if (!plan[i].fill) {
      continue;
    }
    DriveSpec& d = plan[i].spec;
    const std::pair<std::string, int> key{d.split, static_cast<int>(d.surface)};
    const double target = split_target(d.split) * surface_share(d.split, d.surface);
    const double per = (target - used[key]) / fills[key];
    // on the 200 Hz grid
    d.duration_s = std::max(20.0, std::round(per * kTruthRate_hz) / kTruthRate_hz);
    add_scenario_faults(d);
    done[i] = run_drive(d);
  }
  // 3. write
  std::vector<ManifestRow> rows;
  for (std::size_t i = 0; i < plan.size(); ++i) {
    const DriveResult& r = done[i];
    const std::size_t frames = writer(r, dir);
    rows.push_back(manifest_row(r, frames));
    if (verbose) {
      std::printf("%-30s %-10s %-6s %8.2f s  %7zu frames  peak %.2f g  rear slip %.1f deg\n", r.spec.name.c_str(),
                  r.spec.split.c_str(), rows.back().surface.c_str(), r.duration_s, frames, rows.back().peak_ay_g,
                  rows.back().peak_beta_rear_deg);
    }
  }
  const std::string mpath = dir + "/manifest.csv";
  std::FILE* m = std::fopen(mpath.c_str(), "wb");
  if (m == nullptr) {
    throw std::runtime_error("cannot write " + mpath);
  }
  std::fprintf(m, "# velest-sim standard dataset, seed %llu (mirrors Table I of Srinivasan et al. 2020)\n",
               static_cast<unsigned long long>(seed));
  if (options.randomise) {
    std::fprintf(m, "# randomised cars and sensors: each drive's values in its meta file's [variation]\n");
  }
  if (options.fs_rules_layouts) {
    std::fprintf(m, "# every second autocross drive on a layout by the Formula Student rules (track fs-rules)\n");
  }
  std::fprintf(
      m, "drive,split,surface,track,duration_s,ambient_C,aggression,seed,frames,peak_ay_g,peak_beta_rear_deg,faults\n");
  for (const ManifestRow& r : rows) {
    std::fprintf(m, "%s,%s,%s,%s,%.3f,%.1f,%.2f,%llu,%zu,%.3f,%.2f,%s\n", r.drive.c_str(), r.split.c_str(),
                 r.surface.c_str(), r.track.c_str(), r.duration_s, r.ambient_C, r.aggression,
                 static_cast<unsigned long long>(r.seed), r.frames, r.peak_ay_g, r.peak_beta_rear_deg,
                 r.faults.c_str());
  }
  (void)std::fclose(m);
  return rows;
}

}  // namespace velest::sim
