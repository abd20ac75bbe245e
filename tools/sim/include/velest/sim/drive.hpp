#pragma once
/// @file
/// One drive: a car on a track on a surface, the driver, the sensors and the
/// faults, simulated at 1 kHz; the ground truth on the 200 Hz grid and the
/// sensor event stream. Writers for the drive's files (see tools/sim/README.md):
///   <name>.truth.csv   ground truth, 200 Hz
///   <name>.log         candump -L log of the sensor frames (can_log.hpp)
///   <name>.meta.toml   what the drive is (track, surface, temperature, seed, faults)

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "velest/sim/car.hpp"
#include "velest/sim/driver.hpp"
#include "velest/sim/sensors.hpp"
#include "velest/sim/surface.hpp"
#include "velest/sim/track.hpp"
#include "velest/sim/variation.hpp"

namespace velest::sim {

inline constexpr int kTruthFormatVersion = 1;
inline constexpr double kTruthRate_hz = 200.0;
inline constexpr double kSimStep_s = 0.001;
/// Unix time of t = 0 of a drive unless the spec sets one (2026-06-01T10:00:00Z).
inline constexpr double kDefaultT0_unix_s = 1780308000.0;

/// kAutocross: the procedural layouts (make_autocross); kFsRules: by the Formula Student rules
/// (make_fs_rules, `--layout fs-rules`).
enum class TrackKind : std::uint8_t { kSkidpad, kAcceleration, kAutocross, kCsv, kFsRules };
std::string_view track_kind_name(TrackKind k);
/// True for the generated closed layouts, whose shape comes from DriveSpec::track_seed.
constexpr bool uses_track_seed(TrackKind k) { return k == TrackKind::kAutocross || k == TrackKind::kFsRules; }

struct DriveSpec {
  std::string name = "drive";
  TrackKind track = TrackKind::kAutocross;
  std::uint64_t track_seed = 1;   ///< autocross / fs-rules layout
  double track_length_m = 450.0;  ///< autocross target length
  std::string track_csv;          ///< kCsv: path of the centreline CSV
  SurfaceKind surface = SurfaceKind::kFlat;
  double ambient_C = 25.0;
  double duration_s = 60.0;  ///< closed tracks: exact; open tracks: at most this
  double aggression = 1.0;
  double start_delay_s = 2.0;  ///< standstill at the start
  std::uint64_t seed = 1;      ///< sensors, bumps
  std::vector<Fault> faults;
  double t0_unix_s = kDefaultT0_unix_s;
  std::string split;  ///< dataset split, for the meta file ("" for none)
  /// A randomised car and sensors (variation.hpp), applied on top of run_drive's car and sensors;
  /// none: the given car exactly. Its ambient_C and aggression must equal the spec's (with_variation).
  std::optional<CarVariation> variation;
};

/// `d` with the variation `v`: its ambient temperature and aggression become the variation's.
DriveSpec with_variation(DriveSpec d, const CarVariation& v);

/// One row of the truth file (200 Hz grid).
struct TruthRow {
  double t_s, vx, vy, r, ax, ay, beta, beta_rear;
  std::array<double, kWheels> slip;
  double x, y, psi;
  std::uint32_t event_mask;  ///< bits of TruthEvent
  double steer;
  std::array<double, kWheels> omega, motor_torque, alpha, fz;
  double tyre_temp_C, sensor_temp_C, progress_m;
};

/// Bits of TruthRow::event_mask; the truth file writes them as '|'-joined names.
enum TruthEvent : std::uint32_t {
  kEvStandstill = 1U << 0U,
  kEvLaunch = 1U << 1U,
  kEvDriving = 1U << 2U,
  kEvBraking = 1U << 3U,
  kEvStopped = 1U << 4U,
  kEvHighSlip = 1U << 5U,  ///< |beta_rear| > 6 deg
  kEvFault = 1U << 6U,     ///< a fault is active (names follow from the spec's faults)
};

struct DriveResult {
  DriveSpec spec;
  std::string track_name;
  double track_length_m = 0.0;
  std::vector<TruthRow> truth;
  std::vector<SensorEvent> events;  ///< sorted by t_rx_s
  std::vector<Fault> faults;
  double duration_s = 0.0;
  double peak_ay_m_s2 = 0.0;         ///< largest |ay| (0.1 s moving average)
  double peak_beta_rear_rad = 0.0;   ///< largest |beta_rear| above 3 m/s
  double peak_launch_slip = 0.0;     ///< largest 4-wheel mean slip ratio, first 1.5 s of a launch, vx >= 1 m/s
  double time_0_100_s = -1.0;        ///< from the start of the launch, -1 if not reached
  double max_lateral_error_m = 0.0;  ///< largest distance of the CoG from the centreline
  double steering_offset_rad = 0.0;  ///< the steering sensor's offset (reading less the true angle)
};

/// Builds the track of a spec (throws on a bad CSV).
Track make_track(const DriveSpec& spec);
/// Runs the drive (deterministic: same spec, same result, bit for bit).
DriveResult run_drive(const DriveSpec& spec, const CarParams& car = kDefaultCar,
                      const SensorSpecs& sensors = kDefaultSensors);

/// The message (reserved_seed_message) for the first of the drive's seeds that is one of velest's
/// reserved held-out seeds (reserved_seeds.hpp): its drive seed, its track seed where its layout
/// uses one, its variation seed; none if no seed is reserved. Such a drive is a held-out or benchmark
/// drive: its truth and meta files say `reserved` (velest-features copies it into the feature file,
/// and tools/train refuses it), and only the benchmark and `velest-sim drive --heldout` make one.
[[nodiscard]] std::optional<std::string> reserved_seed_in(const DriveSpec& d);

/// Writers. Each throws std::runtime_error if the file cannot be written.
void write_truth_csv(const DriveResult& r, const std::string& path);
void write_meta(const DriveResult& r, const std::string& path, std::size_t frames_written);
/// The '|'-joined event names of a row.
std::string event_names(const DriveResult& r, const TruthRow& row);

}  // namespace velest::sim
