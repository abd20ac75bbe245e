#pragma once
/// @file
/// Randomised cars and sensors: one drive's variation of the true car (mass, CoG, inertia, tyres,
/// wheel radii), of its sensors (IMU mounting, noise and bias scales, steering offset) and of the
/// conditions (ambient and tyre temperature, driver aggression), drawn from a seed within
/// kVariationRanges. The ECU's car file stays the reference car's: a varied car is a car the
/// estimator does not know exactly, as a team's real car is.
///
/// A drive uses a variation only when its DriveSpec has one (velest-sim dataset --randomise,
/// the benchmark), so drives without one, the standard dataset and its goldens among them, are
/// byte-identical to what they were. Every value is written to the drive's meta file
/// ([variation], variation_fields()), so an evaluation can stratify by it.

#include <array>
#include <cstdint>
#include <string_view>

#include "velest/sim/car.hpp"
#include "velest/sim/sensors.hpp"

namespace velest::sim {

/// A closed interval [lo, hi].
struct Range {
  double lo;
  double hi;
};

/// The ranges every variation is drawn from (uniformly). Relative ones are scales of the
/// reference car's value (kDefaultCar, kDefaultSensors).
struct VariationRanges {
  Range mass_scale{0.90, 1.10};                ///< mass (+-10 %)
  Range cog_x_scale{0.90, 1.10};               ///< lf, the CoG's distance behind the front axle (+-10 %)
  Range cog_height_scale{0.90, 1.10};          ///< h_cg (+-10 %)
  Range yaw_inertia_scale{0.90, 1.10};         ///< I_z (+-10 %)
  Range tyre_friction_scale{0.85, 1.15};       ///< peak friction D, lateral and longitudinal (+-15 %)
  Range tyre_stiffness_scale{0.85, 1.15};      ///< stiffness factor B, lateral and longitudinal (+-15 %)
  Range ambient_C{20.0, 60.0};                 ///< ambient temperature [degC]
  Range tyre_temp_C{20.0, 60.0};               ///< tyre temperature at the start [degC] (at least ambient)
  Range wheel_radius_scale{0.98, 1.02};        ///< each wheel's rolling radius (+-2 %)
  Range imu_offset_m{-0.03, 0.03};             ///< IMU mounting point off the configured one, x and y [m]
  Range imu_yaw_rad{-0.0174533, 0.0174533};    ///< IMU mounting yaw misalignment (+-1 deg) [rad]
  Range noise_scale{0.5, 2.0};                 ///< every sensor's white-noise sigmas
  Range bias_scale{0.5, 2.0};                  ///< every sensor's bias, bias-walk and drift sigmas
  Range steering_offset_rad{-0.0087, 0.0087};  ///< steering sensor calibration offset (+-0.5 deg) [rad]
  Range aggression{1.0, 1.3};                  ///< the driver's lateral-limit multiplier
};
inline constexpr VariationRanges kVariationRanges{};

struct CarVariation {
  std::uint64_t seed = 0;  ///< what it was drawn from (0: set by hand)
  double mass_scale = 1.0;
  double cog_x_scale = 1.0;
  double cog_height_scale = 1.0;
  double yaw_inertia_scale = 1.0;
  double tyre_friction_scale = 1.0;
  double tyre_stiffness_scale = 1.0;
  double ambient_C = 25.0;
  double tyre_temp_C = 25.0;
  std::array<double, kWheels> wheel_radius_scale{1.0, 1.0, 1.0, 1.0};
  std::array<Point2, 2> imu_offset_m{Point2{0.0, 0.0}, Point2{0.0, 0.0}};  ///< IMU1, IMU2
  std::array<double, 2> imu_yaw_rad{0.0, 0.0};
  double noise_scale = 1.0;
  double bias_scale = 1.0;
  double steering_offset_rad = 0.0;
  double aggression = 1.0;
};

/// The variation of `seed` (deterministic; independent of every other generator of a drive).
CarVariation sample_variation(std::uint64_t seed);

/// The true car with the variation applied (mass, CoG position and height, yaw inertia, tyres,
/// wheel radii; the CoG shift moves the wheel and sensor positions, which are measured from it).
CarParams apply_variation(const CarParams& car, const CarVariation& v);
/// The sensors with the variation applied (IMU mounting points and yaw, noise and bias scales,
/// steering offset).
SensorSpecs apply_variation(const SensorSpecs& sensors, const CarVariation& v);
/// True when every value of `v` is inside `r` (the tyre temperature also at least the ambient).
[[nodiscard]] bool variation_in_ranges(const CarVariation& v, const VariationRanges& r = kVariationRanges);

/// One value of a variation by name, as the meta file's [variation] table writes it.
struct VariationField {
  std::string_view name;
  double value;
};
inline constexpr std::size_t kVariationFields = 22;
/// Every value of `v` by name, in the meta file's order (the seed is written apart).
std::array<VariationField, kVariationFields> variation_fields(const CarVariation& v);

}  // namespace velest::sim
