#pragma once
/// @file
/// The steering sensor's offset, learnt while the car drives (MkfModel::kSingleTrack).
///
/// A steering-angle sensor is zeroed by hand, to a few tenths of a degree at best, and a car's toe and
/// alignment add their own. To the single-track model an offset of 0.5 deg is a front slip angle of
/// 0.009 rad the tyres do not have: about 300 N of lateral force on the front axle, which the force
/// balance can only explain with a wrong vy. On the randomised cars (offsets up to +-0.5 deg and the
/// sensor's own) the filter's drive-mean vy error followed the offset (correlation 0.71 over 31 drives;
/// tools/eval/README.md, "Steering offset").
///
/// What makes it observable: for a single-track car the two axles' slip angles differ by
///   alpha_f - alpha_r = delta - (lf + lr) r / vx,
/// whatever vy is, and where the tyres are linear (small lateral acceleration) that difference is
/// K ay, K the car's understeer gradient. So the measured angle is
///   delta_m = offset + (lf + lr) r / vx + K ay
/// and offset and K are the least-squares fit of y = delta_m - (lf + lr) r / vx on (1, ay) over the
/// samples taken where vx is above a least speed and |ay| below a bound. The fit is exponentially
/// weighted over tau_s of sampled time (a car's offset does not change while it drives; the weighting
/// only keeps the sums bounded and lets a knocked sensor be relearnt) and starts from a prior worth
/// prior_s seconds of samples at offset 0 (the car file's zero) and K 0, so that the first seconds of
/// samples move it only as far as they show. Yaw rate, ay and vx are the filter's own states; the
/// offset is clamped to +-max_abs_rad.

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "velest/platform/realtime.hpp"

namespace velest::estimation {

/// When and how fast the steering offset is learnt (the app's `[mkf] steering_offset_*` keys).
struct SteeringOffsetConfig {
  double tau_s{60.0};         ///< time constant, in sampled time (s); 0: off (the sensor as it reads)
  double min_speed_m_s{8.0};  ///< below this the kinematic term (lf + lr) r / vx is too sensitive to vx
  double max_ay_m_s2{3.0};    ///< the tyres' linear range: slip angles proportional to the forces
  double prior_s{2.0};        ///< the prior's weight (offset 0, K 0) in seconds of samples
  double max_abs_rad{0.05};   ///< the largest offset estimated (about 3 deg)
};

/// The steering offset (rad, measured minus true road-wheel angle) and the understeer gradient fitted with it.
class SteeringOffsetEstimate {
 public:
  explicit SteeringOffsetEstimate(const SteeringOffsetConfig& c = {}) noexcept : cfg_{c} { reset(); }

  void reset() noexcept {
    s11_ = s12_ = s22_ = b1_ = b2_ = 0.0;
    offset_ = 0.0;
    gradient_ = 0.0;
    samples_ = 0;
    sampled_s_ = 0.0;
  }

  /// One sample over dt seconds: the measured steering angle (rad), yaw rate (rad/s), forward speed (m/s),
  /// lateral acceleration (m/s^2) and wheelbase lf + lr (m). The caller checks the sensors' health; this
  /// checks the driving conditions (SteeringOffsetConfig). True: taken.
  VELEST_RT bool observe(double delta_rad, double yaw_rate_rad_s, double vx_m_s, double ay_m_s2, double wheelbase_m,
                         double dt) noexcept {
    if (!(cfg_.tau_s > 0.0) || !(dt > 0.0) || !(vx_m_s > cfg_.min_speed_m_s) ||
        !(std::fabs(ay_m_s2) < cfg_.max_ay_m_s2) || !std::isfinite(delta_rad) || !std::isfinite(yaw_rate_rad_s) ||
        !(wheelbase_m > 0.0)) {
      return false;
    }
    const double y = delta_rad - kinematic_rad(yaw_rate_rad_s, vx_m_s, wheelbase_m);
    const double keep = cfg_.tau_s / (cfg_.tau_s + dt);
    s11_ = keep * s11_ + dt;
    s12_ = keep * s12_ + dt * ay_m_s2;
    s22_ = keep * s22_ + dt * ay_m_s2 * ay_m_s2;
    b1_ = keep * b1_ + dt * y;
    b2_ = keep * b2_ + dt * ay_m_s2 * y;
    // (S + prior) theta = b, the prior prior_s seconds at offset 0 and K 0 (ay in m/s^2: 1 m/s^2 of it).
    const double a11 = s11_ + cfg_.prior_s;
    const double a22 = s22_ + cfg_.prior_s;
    const double det = a11 * a22 - s12_ * s12_;
    if (det > 0.0) {
      offset_ = std::clamp((a22 * b1_ - s12_ * b2_) / det, -cfg_.max_abs_rad, cfg_.max_abs_rad);
      gradient_ = (a11 * b2_ - s12_ * b1_) / det;
    }
    ++samples_;
    sampled_s_ += dt;
    return true;
  }

  /// The angle a yaw rate asks for at a speed with no slip-angle difference between the axles, (lf + lr) r / vx
  /// (rad): the term the fit subtracts from the measured angle.
  [[nodiscard]] VELEST_RT static double kinematic_rad(double yaw_rate_rad_s, double vx_m_s,
                                                      double wheelbase_m) noexcept {
    return wheelbase_m * yaw_rate_rad_s / vx_m_s;
  }
  /// The angle the sensor should read now by the fit, (lf + lr) r / vx + K ay + offset (rad): where the
  /// tyres are near enough linear, what a sensor that still follows the wheels reads (a frozen one does not).
  [[nodiscard]] VELEST_RT double predicted_angle_rad(double yaw_rate_rad_s, double vx_m_s, double ay_m_s2,
                                                     double wheelbase_m) const noexcept {
    return kinematic_rad(yaw_rate_rad_s, vx_m_s, wheelbase_m) + gradient_ * ay_m_s2 + offset_;
  }

  /// The offset to subtract from the measured angle (rad).
  [[nodiscard]] double offset_rad() const noexcept { return offset_; }
  /// The understeer gradient fitted with it (rad per m/s^2).
  [[nodiscard]] double gradient_rad_per_m_s2() const noexcept { return gradient_; }
  [[nodiscard]] std::uint64_t samples() const noexcept { return samples_; }
  [[nodiscard]] double sampled_s() const noexcept { return sampled_s_; }
  [[nodiscard]] const SteeringOffsetConfig& config() const noexcept { return cfg_; }

 private:
  SteeringOffsetConfig cfg_;
  double s11_{0.0}, s12_{0.0}, s22_{0.0}, b1_{0.0}, b2_{0.0};  ///< weighted sums of (1, ay) (1, ay)^T and (1, ay) y
  double offset_{0.0};
  double gradient_{0.0};
  std::uint64_t samples_{0};
  double sampled_s_{0.0};
};

}  // namespace velest::estimation
