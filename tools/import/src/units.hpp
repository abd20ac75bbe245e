#pragma once
// Units of a team's logs and their dimensions: the importer converts every
// column into the unit that nn/include/velest/nn/features.hpp gives its
// signal, and refuses a unit of another dimension (km/h for an acceleration).
// Off-car tool code.

#include <optional>
#include <string>
#include <string_view>

namespace velest::import {

enum class Dimension : unsigned char { kAcceleration, kAngularRate, kSpeed, kAngle, kTorque, kTime };

[[nodiscard]] std::string_view name(Dimension d) noexcept;

struct Unit {
  std::string_view name;
  Dimension dimension;
  double to_si;  ///< SI value = value * to_si (m/s^2, rad/s, m/s, rad, N m, s)
};

/// The unit called `name` ("g", "deg/s", "km/h", ...), or nullopt.
[[nodiscard]] std::optional<Unit> find_unit(std::string_view name) noexcept;

/// Every known unit name, comma-separated (for error messages).
[[nodiscard]] std::string unit_names();

/// Dimension of one of velest's own unit strings (features.hpp: "m/s^2",
/// "rad/s", "N m", "rad", "m/s"), or nullopt.
[[nodiscard]] std::optional<Dimension> dimension_of_velest_unit(std::string_view velest_unit) noexcept;

}  // namespace velest::import
