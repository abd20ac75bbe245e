#include "units.hpp"

#include <array>
#include <numbers>

namespace velest::import {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kStandardGravity = 9.80665;  // m/s^2 per g (CGPM 1901)

constexpr std::array<Unit, 19> kUnits{{
    {"m/s^2", Dimension::kAcceleration, 1.0},
    {"m/s2", Dimension::kAcceleration, 1.0},
    {"g", Dimension::kAcceleration, kStandardGravity},
    {"rad/s", Dimension::kAngularRate, 1.0},
    {"deg/s", Dimension::kAngularRate, kDeg},
    {"rpm", Dimension::kAngularRate, 2.0 * std::numbers::pi / 60.0},
    {"m/s", Dimension::kSpeed, 1.0},
    {"km/h", Dimension::kSpeed, 1.0 / 3.6},
    {"mph", Dimension::kSpeed, 0.44704},
    {"rad", Dimension::kAngle, 1.0},
    {"deg", Dimension::kAngle, kDeg},
    {"N m", Dimension::kTorque, 1.0},
    {"Nm", Dimension::kTorque, 1.0},
    {"kN m", Dimension::kTorque, 1000.0},
    {"s", Dimension::kTime, 1.0},
    {"ms", Dimension::kTime, 1e-3},
    {"us", Dimension::kTime, 1e-6},
    {"ns", Dimension::kTime, 1e-9},
    {"min", Dimension::kTime, 60.0},
}};

}  // namespace

std::string_view name(Dimension d) noexcept {
  switch (d) {
    case Dimension::kAcceleration:
      return "acceleration";
    case Dimension::kAngularRate:
      return "angular rate";
    case Dimension::kSpeed:
      return "speed";
    case Dimension::kAngle:
      return "angle";
    case Dimension::kTorque:
      return "torque";
    case Dimension::kTime:
      return "time";
  }
  return "?";
}

std::optional<Unit> find_unit(std::string_view name) noexcept {
  for (const Unit& u : kUnits) {
    if (u.name == name) {
      return u;
    }
  }
  return std::nullopt;
}

std::string unit_names() {
  std::string out;
  for (const Unit& u : kUnits) {
    out.append(out.empty() ? "" : ", ").append(u.name);
  }
  return out;
}

std::optional<Dimension> dimension_of_velest_unit(std::string_view velest_unit) noexcept {
  if (velest_unit == "m/s^2") {
    return Dimension::kAcceleration;
  }
  if (velest_unit == "rad/s") {
    return Dimension::kAngularRate;
  }
  if (velest_unit == "m/s") {
    return Dimension::kSpeed;
  }
  if (velest_unit == "rad") {
    return Dimension::kAngle;
  }
  if (velest_unit == "N m") {
    return Dimension::kTorque;
  }
  return std::nullopt;
}

}  // namespace velest::import
