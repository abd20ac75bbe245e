#pragma once
// The estimator runner of tools/eval: a candump log of a drive through the CAN
// decoder, the conversion into estimator samples, the 200 Hz zero-order hold
// and the MKF, writing one CSV row per grid step. Off-line tool code: it
// allocates and does file I/O freely; the per-step path is the same code the
// app runs (ZeroOrderHold + MixedKalmanFilter).

#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>

#include "velest/app/can_layouts.hpp"
#include "velest/app/car.hpp"
#include "velest/drivers/velest_db.hpp"
#include "velest/estimation/mkf.hpp"
#include "velest/estimation/vehicle.hpp"
#include "velest/estimation/zoh.hpp"

namespace velest::eval {

/// The car ([vehicle] of the configuration file), as the app reads it.
using CarParams = app::CarConfig;

/// Reads "# ... t0 ... <number>" comment lines of a ground-truth CSV: the drive's t0 in unix seconds.
std::optional<double> read_truth_t0(const std::string& truth_csv);

struct RunOptions {
  std::string log_path;
  std::optional<double> t0_unix_s;  ///< grid origin; default: the first record's time
  estimation::MkfConfig mkf{};
  CarParams car{};
  /// The CAN database the log is decoded with (velest.dbc, or the car's [can].dbc + mapping).
  app::CanLayouts layouts{app::builtin_can_layouts()};
};

/// Reads a car configuration file (app/config/fs-car.toml) as velest does:
/// [vehicle], the [mkf] tuning and the CAN database ([can].dbc, [can].mapping)
/// into `opt` (its MKF mode is kept). Returns the first error message, or "".
std::string read_config(const std::string& path, RunOptions& opt);

struct RunSummary {
  std::uint64_t records{0};
  std::uint64_t malformed_lines{0};
  std::uint64_t decode_errors{0};
  std::uint64_t unknown_ids{0};
  std::uint64_t inputs{0};
  std::uint64_t steps{0};
  estimation::MkfStats mkf{};
  estimation::ZohStats zoh{};
};

/// The CSV header written by run_drive (one line, no newline).
const char* csv_header() noexcept;

/// Runs the drive and writes the CSV to `out`. Returns an error message, or "" on success.
std::string run_drive(const RunOptions& opt, std::FILE* out, RunSummary& summary);

}  // namespace velest::eval
