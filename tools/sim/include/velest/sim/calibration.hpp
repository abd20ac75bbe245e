#pragma once
/// @file
/// The calibration figures of the true car against the paper's: 0-100 km/h time
/// and peak slip ratio of a standing launch, peak lateral acceleration on dry
/// asphalt (nominal driver), peak rear-axle sideslip in aggressive cornering.

namespace velest::sim {

struct CalibrationFigures {
  double time_0_100_s = -1.0;     ///< acceleration event, flat, 25 degC
  double peak_launch_slip = 0.0;  ///< largest 4-wheel mean slip ratio in the first 1.5 s, vx >= 1 m/s
  double peak_lateral_g = 0.0;    ///< largest |ay| (0.1 s average), autocross, flat, aggression 1.0
  double peak_rear_sideslip_deg =
      0.0;  ///< largest |beta_rear| above 3 m/s, autocross, flat, aggression kHighSlipAggression
};

/// The scenarios behind the figures (fixed seeds): what test/sim/calibration_test.cpp
/// checks and `velest-sim calibrate` prints.
CalibrationFigures measure_calibration();

}  // namespace velest::sim
