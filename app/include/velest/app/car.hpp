#pragma once
/// @file
/// The car as the ECU sees it: the [vehicle] table of the configuration file
/// (app/config/fs-car.toml for the reference car).

#include <string>

#include "velest/app/config_reader.hpp"
#include "velest/estimation/vehicle.hpp"

namespace velest::app {

struct CarConfig {
  std::string name;
  estimation::VehicleGeometry geometry;
  /// Motor revolutions per wheel revolution: the inverters report motor speed
  /// and torque; the estimator wants wheel-side values.
  double gear_ratio{1.0};
};

/// Reads [vehicle] (every key required). Problems are recorded in `r`.
[[nodiscard]] CarConfig read_car(ConfigReader& r);

/// The reference car's configuration file in the source tree.
[[nodiscard]] std::string default_car_file();

}  // namespace velest::app
