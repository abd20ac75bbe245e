// The true car reproduces the paper's figures (Srinivasan et al. 2020, fs-car-facts.md).
#include "velest/sim/calibration.hpp"

#include <gtest/gtest.h>

namespace velest::sim {
namespace {

class Calibration : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { figures_ = measure_calibration(); }
  static CalibrationFigures figures_;
};
CalibrationFigures Calibration::figures_{};

TEST_F(Calibration, ZeroToHundredInAbout2point1Seconds) {
  EXPECT_GT(figures_.time_0_100_s, 1.9);
  EXPECT_LT(figures_.time_0_100_s, 2.3);
}

TEST_F(Calibration, LaunchSlipAbout20Percent) {
  EXPECT_GT(figures_.peak_launch_slip, 0.15);
  EXPECT_LT(figures_.peak_launch_slip, 0.28);
}

TEST_F(Calibration, LateralAccelerationUpTo1point7g) {
  EXPECT_GT(figures_.peak_lateral_g, 1.6);
  EXPECT_LT(figures_.peak_lateral_g, 1.85);
}

TEST_F(Calibration, RearAxleSideslipAbout10DegreesWhenAggressive) {
  EXPECT_GT(figures_.peak_rear_sideslip_deg, 8.0);
  EXPECT_LT(figures_.peak_rear_sideslip_deg, 13.0);
}

}  // namespace
}  // namespace velest::sim
