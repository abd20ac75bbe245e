#include "velest/sim/calibration.hpp"

#include <algorithm>

#include "velest/sim/drive.hpp"

namespace velest::sim {

CalibrationFigures measure_calibration() {
  CalibrationFigures c;
  DriveSpec accel;
  accel.name = "calib_accel";
  accel.track = TrackKind::kAcceleration;
  accel.surface = SurfaceKind::kFlat;
  accel.duration_s = 30.0;
  const DriveResult a = run_drive(accel);
  c.time_0_100_s = a.time_0_100_s;
  c.peak_launch_slip = a.peak_launch_slip;
  for (std::uint64_t track_seed : {11U, 12U, 13U}) {
    DriveSpec d;
    d.name = "calib_autox";
    d.track = TrackKind::kAutocross;
    d.track_seed = track_seed;
    d.track_length_m = 400.0;
    d.surface = SurfaceKind::kFlat;
    d.duration_s = 45.0;
    d.aggression = 1.0;
    c.peak_lateral_g = std::max(c.peak_lateral_g, run_drive(d).peak_ay_m_s2 / kGravity_m_s2);
    d.aggression = kHighSlipAggression;
    c.peak_rear_sideslip_deg =
        std::max(c.peak_rear_sideslip_deg, run_drive(d).peak_beta_rear_rad * 180.0 / 3.141592653589793);
  }
  return c;
}

}  // namespace velest::sim
