#include "velest/sim/variation.hpp"

#include <algorithm>

#include "velest/sim/rng.hpp"

namespace velest::sim {
namespace {

double draw(Rng& rng, Range r) { return rng.uniform(r.lo, r.hi); }
bool inside(double v, Range r) { return v >= r.lo && v <= r.hi; }

void scale_imu(ImuSpec& imu, const CarVariation& v, double mount_yaw_rad) {
  imu.accel_noise_m_s2 *= v.noise_scale;
  imu.gyro_noise_rad_s *= v.noise_scale;
  imu.accel_bias_m_s2 *= v.bias_scale;
  imu.gyro_bias_rad_s *= v.bias_scale;
  imu.accel_bias_walk *= v.bias_scale;
  imu.gyro_bias_walk *= v.bias_scale;
  imu.accel_temp_m_s2_per_C *= v.bias_scale;
  imu.gyro_temp_rad_s_per_C *= v.bias_scale;
  imu.mount_yaw_rad += mount_yaw_rad;
}

}  // namespace

CarVariation sample_variation(std::uint64_t seed) {
  const VariationRanges& r = kVariationRanges;
  Rng rng(derive_seed(seed, 0xCA7));
  CarVariation v;
  v.seed = seed;
  v.mass_scale = draw(rng, r.mass_scale);
  v.cog_x_scale = draw(rng, r.cog_x_scale);
  v.cog_height_scale = draw(rng, r.cog_height_scale);
  v.yaw_inertia_scale = draw(rng, r.yaw_inertia_scale);
  v.tyre_friction_scale = draw(rng, r.tyre_friction_scale);
  v.tyre_stiffness_scale = draw(rng, r.tyre_stiffness_scale);
  v.ambient_C = draw(rng, r.ambient_C);
  // tyres start at the ambient temperature or warmer (warmers, a previous run)
  v.tyre_temp_C = rng.uniform(v.ambient_C, r.tyre_temp_C.hi);
  for (double& s : v.wheel_radius_scale) {
    s = draw(rng, r.wheel_radius_scale);
  }
  for (Point2& p : v.imu_offset_m) {
    p.x_m = draw(rng, r.imu_offset_m);
    p.y_m = draw(rng, r.imu_offset_m);
  }
  for (double& a : v.imu_yaw_rad) {
    a = draw(rng, r.imu_yaw_rad);
  }
  v.noise_scale = draw(rng, r.noise_scale);
  v.bias_scale = draw(rng, r.bias_scale);
  v.steering_offset_rad = draw(rng, r.steering_offset_rad);
  v.aggression = draw(rng, r.aggression);
  return v;
}

CarParams apply_variation(const CarParams& car, const CarVariation& v) {
  CarParams c = car;
  c.mass_kg *= v.mass_scale;
  c.yaw_inertia_kg_m2 *= v.yaw_inertia_scale;
  c.cog_height_m *= v.cog_height_scale;
  // Every position is measured from the CoG: a CoG dx further back moves everything forward by dx.
  const double dx = (v.cog_x_scale - 1.0) * car.lf_m();
  for (Point2& p : c.wheel_pos) {
    p.x_m += dx;
  }
  for (Point2* p : {&c.optical_pos, &c.gnss_pos}) {
    p->x_m += dx;
  }
  c.imu1_pos = {car.imu1_pos.x_m + dx + v.imu_offset_m[0].x_m, car.imu1_pos.y_m + v.imu_offset_m[0].y_m};
  c.imu2_pos = {car.imu2_pos.x_m + dx + v.imu_offset_m[1].x_m, car.imu2_pos.y_m + v.imu_offset_m[1].y_m};
  for (std::size_t i = 0; i < kWheels; ++i) {
    c.wheel_radius_m[i] *= v.wheel_radius_scale[i];
  }
  for (MagicFormula* mf : {&c.tyre.lateral, &c.tyre.longitudinal}) {
    mf->D *= v.tyre_friction_scale;
    mf->B *= v.tyre_stiffness_scale;
  }
  return c;
}

SensorSpecs apply_variation(const SensorSpecs& sensors, const CarVariation& v) {
  SensorSpecs s = sensors;
  scale_imu(s.imu1, v, v.imu_yaw_rad[0]);
  scale_imu(s.imu2, v, v.imu_yaw_rad[1]);
  s.encoder_speed_noise_rpm *= v.noise_scale;
  s.torque_noise_Nm *= v.noise_scale;
  s.steering_noise_rad *= v.noise_scale;
  s.optical_noise_m_s *= v.noise_scale;
  s.optical_scale_noise *= v.noise_scale;
  s.gnss_noise_m_s *= v.noise_scale;
  s.torque_offset_Nm *= v.bias_scale;
  s.torque_scale_error *= v.bias_scale;
  s.steering_offset_rad *= v.bias_scale;
  s.steering_offset_mean_rad += v.steering_offset_rad;
  return s;
}

bool variation_in_ranges(const CarVariation& v, const VariationRanges& r) {
  bool ok = inside(v.mass_scale, r.mass_scale) && inside(v.cog_x_scale, r.cog_x_scale) &&
            inside(v.cog_height_scale, r.cog_height_scale) && inside(v.yaw_inertia_scale, r.yaw_inertia_scale) &&
            inside(v.tyre_friction_scale, r.tyre_friction_scale) &&
            inside(v.tyre_stiffness_scale, r.tyre_stiffness_scale) && inside(v.ambient_C, r.ambient_C) &&
            inside(v.tyre_temp_C, r.tyre_temp_C) && v.tyre_temp_C >= v.ambient_C &&
            inside(v.noise_scale, r.noise_scale) && inside(v.bias_scale, r.bias_scale) &&
            inside(v.steering_offset_rad, r.steering_offset_rad) && inside(v.aggression, r.aggression);
  for (const double s : v.wheel_radius_scale) {
    ok = ok && inside(s, r.wheel_radius_scale);
  }
  for (const Point2& p : v.imu_offset_m) {
    ok = ok && inside(p.x_m, r.imu_offset_m) && inside(p.y_m, r.imu_offset_m);
  }
  for (const double a : v.imu_yaw_rad) {
    ok = ok && inside(a, r.imu_yaw_rad);
  }
  return ok;
}

std::array<VariationField, kVariationFields> variation_fields(const CarVariation& v) {
  return {{{"mass_scale", v.mass_scale},
           {"cog_x_scale", v.cog_x_scale},
           {"cog_height_scale", v.cog_height_scale},
           {"yaw_inertia_scale", v.yaw_inertia_scale},
           {"tyre_friction_scale", v.tyre_friction_scale},
           {"tyre_stiffness_scale", v.tyre_stiffness_scale},
           {"ambient_C", v.ambient_C},
           {"tyre_temp_C", v.tyre_temp_C},
           {"wheel_radius_scale_fl", v.wheel_radius_scale[kFL]},
           {"wheel_radius_scale_fr", v.wheel_radius_scale[kFR]},
           {"wheel_radius_scale_rl", v.wheel_radius_scale[kRL]},
           {"wheel_radius_scale_rr", v.wheel_radius_scale[kRR]},
           {"imu1_offset_x_m", v.imu_offset_m[0].x_m},
           {"imu1_offset_y_m", v.imu_offset_m[0].y_m},
           {"imu2_offset_x_m", v.imu_offset_m[1].x_m},
           {"imu2_offset_y_m", v.imu_offset_m[1].y_m},
           {"imu1_yaw_rad", v.imu_yaw_rad[0]},
           {"imu2_yaw_rad", v.imu_yaw_rad[1]},
           {"noise_scale", v.noise_scale},
           {"bias_scale", v.bias_scale},
           {"steering_offset_rad", v.steering_offset_rad},
           {"aggression", v.aggression}}};
}

}  // namespace velest::sim
