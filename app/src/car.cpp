#include "velest/app/car.hpp"

#include <cstdlib>

namespace velest::app {
namespace {
constexpr std::string_view kT = "vehicle";
constexpr double kMaxLeverM = 5.0;

estimation::Vec2 point(ConfigReader& r, std::string_view key) {
  const auto a = r.numbers<2>(kT, key, -kMaxLeverM, kMaxLeverM);
  return {a[0], a[1]};
}
}  // namespace

CarConfig read_car(ConfigReader& r) {
  CarConfig c;
  c.name = r.string(kT, "name");
  auto& g = c.geometry;
  g.wheel_m = {point(r, "wheel_fl_m"), point(r, "wheel_fr_m"), point(r, "wheel_rl_m"), point(r, "wheel_rr_m")};
  const auto radii = r.numbers<4>(kT, "wheel_radius_m", 0.05, 1.0);
  for (std::size_t i = 0; i < radii.size(); ++i) {
    g.wheel_radius_m[i] = radii[i];
  }
  c.gear_ratio = r.number(kT, "gear_ratio", 0.1, 100.0);
  g.imu_m = {point(r, "imu1_m"), point(r, "imu2_m")};
  g.velocity_sensor_m = {point(r, "optical_m"), point(r, "gnss_m")};
  if (r.ok()) {
    switch (estimation::validate(g)) {
      case estimation::GeometryError::kNone:
        break;
      case estimation::GeometryError::kNonFinite:
        r.fail(kT, "wheel_*_m", "a value is not finite");
        break;
      case estimation::GeometryError::kBadRadius:
        r.fail(kT, "wheel_radius_m", "a radius is outside (0.05, 1.0) m");
        break;
      case estimation::GeometryError::kWheelsNotAtCorners:
        r.fail(kT, "wheel_*_m", "front wheels must be ahead of the rear ones and left wheels left of right ones");
        break;
    }
  }
  return c;
}

std::string default_car_file() {
  const char* src = std::getenv("VELEST_SOURCE_DIR");
  return std::string{src != nullptr ? src : VELEST_DEFAULT_SOURCE_DIR} + "/app/config/fs-car.toml";
}

}  // namespace velest::app
