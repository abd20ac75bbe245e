#pragma once
// velest-import: a team's CSV logs -> the dataset format of the simulator's
// drives (tools/sim/README.md): a candump log encoded with velest's own DBC by
// the drivers' Encoder (so no scaling is repeated here), the reference
// columns on the grid (<name>.truth.csv) and <name>.meta.toml.
//
// The mapping file (TOML, tools/import/README.md) says which CSV column is
// which velest signal (features.hpp names), its unit, and how rows are timed.
// Every problem is an ImportError naming the file and line (the CSV's, or the
// mapping's for a mapping problem); nothing is silently filled.
// Off-car tool code: allocates and throws.

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "units.hpp"
#include "velest/app/car.hpp"
#include "velest/drivers/can_frame.hpp"
#include "velest/drivers/velest_db.hpp"
#include "velest/nn/features.hpp"

namespace velest::import {

struct ImportError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// The reference velocity sensors (the reference MKF's inputs, never the network's).
enum class RefSensor : unsigned char { kOpticalVx, kOpticalVy, kGnssVx, kGnssVy };
inline constexpr std::size_t kRefSensorCount = 4;
[[nodiscard]] std::string_view name(RefSensor s) noexcept;

/// What a mapped column feeds.
enum class Target : unsigned char {
  kSignal,     ///< a network input signal ([signals]), encoded into the log
  kRefSensor,  ///< a reference velocity sensor ([reference_sensors]), encoded into the log
  kReference,  ///< a reference state ([reference]): written to <name>.truth.csv
};

struct ColumnMap {
  std::string key;     ///< velest's name: "imu1_ax", "optical_vx", "vy"
  std::string column;  ///< the CSV header's name
  Unit unit{};
  double scale{1.0};     ///< SI value = cell * unit.to_si * scale (e.g. -1 for an axis pointing right)
  bool at_motor{false};  ///< wheel speed or torque measured at the motor: through [vehicle] gear_ratio
  /// steering_angle only: the column is the steering-wheel angle, this many degrees of it per degree of
  /// the front road wheels (velest's steering_angle is the front road-wheel angle, positive left); 0: none
  double steering_ratio{0.0};
  std::size_t line{0};  ///< line in the mapping file
  Target target{Target::kSignal};
  nn::Signal signal{};
  nn::Output output{};
  RefSensor sensor{};
};

struct Mapping {
  std::string origin;
  char delimiter{','};
  std::string time_column;                ///< empty: rows at a fixed rate
  std::vector<std::string> time_columns;  ///< time_column and its alternatives: each file uses the first it has
  Unit time_unit{"s", Dimension::kTime, 1.0};
  double rate_hz{0.0};             ///< > 0 without a time column: row k at k / rate_hz
  double t0_unix_s{0.0};           ///< unix time of time 0 (0: the time column is unix time)
  double max_gap_s{0.1};           ///< a sensor's sample interval above this is an error
  bool empty_is_no_sample{false};  ///< empty cells: "error" (default) or "no_sample" (the sensor did not report)
  std::vector<ColumnMap> columns;
};

/// Parses a mapping; throws ImportError "<origin>:<line>: ...".
[[nodiscard]] Mapping parse_mapping(std::string_view text, const std::string& origin);
[[nodiscard]] Mapping read_mapping(const std::string& path);

struct TimedFrame {
  std::int64_t t_ns{0};
  drivers::CanFrame frame{};
};

struct ImportedDrive {
  std::vector<std::string> files;
  std::vector<TimedFrame> frames;                         ///< sorted by time, every frame in velest's DBC
  std::int64_t t0_ns{0};                                  ///< the first sample (microseconds, like candump)
  std::int64_t end_ns{0};                                 ///< the last sample
  std::vector<nn::Signal> signals;                        ///< network signals the drive has
  std::vector<RefSensor> ref_sensors;                     ///< reference sensors it has
  std::vector<nn::Output> reference;                      ///< states with a reference column
  double rate_hz{200.0};                                  ///< grid of the reference file
  std::vector<std::vector<std::int64_t>> reference_t_ns;  ///< [reference.size()]: the samples' times
  std::vector<std::vector<double>> reference_v;           ///< [reference.size()]: their SI values
  std::vector<std::vector<double>> reference_grid;        ///< [reference.size()][rows], NaN before the first sample
  std::size_t csv_rows{0};
};

/// Imports one drive made of `files` (each a CSV with the mapping's time
/// column); every mapped column must be in exactly one of them, and one
/// sensor's columns (IMU1's three, an inverter's two) in the same file.
/// The reference columns are resampled onto t0 + k / rate_hz by zero-order hold.
[[nodiscard]] ImportedDrive import_csv(const Mapping& m, const app::CarConfig& car,
                                       const std::vector<std::string>& files, double rate_hz);

/// (Re)computes reference_grid from the samples on t0_ns + k / rate_hz up to end_ns.
void grid_reference(ImportedDrive& d);

/// A candump log in the car's own DBC ([can].dbc + [can].mapping of the
/// velest configuration `config_path`, exactly as `velest` decodes it) ->
/// the same frames in velest's DBC (frames that fail to decode are dropped, as
/// velest drops them, and counted). `reference` (optional, a CSV import whose
/// mapping has only [reference] columns) supplies the reference states.
struct CandumpImport {
  ImportedDrive drive;
  std::uint64_t decode_errors{0};
  std::uint64_t not_inputs{0};  ///< frames the layout does not map to a sensor
};
[[nodiscard]] CandumpImport import_candump(const std::string& log, const std::string& config_path, double rate_hz,
                                           const ImportedDrive* reference);

/// Creates the folder `path` is in (and its parents), as `velest-sim drive --out` does; an
/// ImportError naming the folder and the system's reason if it cannot.
void create_parent_directory(const std::string& path);

/// Writes <out_base>.log, <out_base>.truth.csv (the reference columns) and <out_base>.meta.toml,
/// creating <out_base>'s folder if it is missing.
void write_drive(const ImportedDrive& d, const std::string& out_base, const std::string& split,
                 const std::string& mapping_path, const app::CarConfig& car);

/// Column value (the mapping's unit) -> velest's SI value of its signal, and back.
/// A wheel speed given as a speed (m/s, km/h) is divided by that wheel's rolling
/// radius; `at_motor` goes through the gear ratio (the inverse of SensorFrontend).
[[nodiscard]] double to_velest(const ColumnMap& c, const app::CarConfig& car, double cell) noexcept;
[[nodiscard]] double from_velest(const ColumnMap& c, const app::CarConfig& car, double si) noexcept;

/// Wheel-side SI values -> the inverter's bus quantities (motor rpm, motor N m): the inverse of SensorFrontend.
[[nodiscard]] double wheel_rad_s_to_motor_rpm(const app::CarConfig& car, double omega_rad_s) noexcept;
[[nodiscard]] double wheel_nm_to_motor_nm(const app::CarConfig& car, double torque_nm) noexcept;

struct ExportOptions {
  std::string log;      ///< a drive's candump log (velest's DBC)
  std::string truth;    ///< optional: <drive>.truth.csv for the reference columns
  std::string out;      ///< CSV to write
  double rate_hz{0.0};  ///< > 0: one row per 1/rate (a logger's sampling); 0: one row per CAN frame
};

/// The stand-in for a team's logger: writes the CSV that `m` describes from a
/// velest drive, through the app's decode + SensorFrontend (+ zero-order hold
/// at a fixed rate). One row per frame (rate 0) leaves the other sensors'
/// cells empty, which needs `empty_cells = "no_sample"` in the mapping.
void export_csv(const Mapping& m, const app::CarConfig& car, const ExportOptions& o);

}  // namespace velest::import
