#pragma once
/// @file
/// The wheels' rolling radii relative to each other, learnt while the car drives (MkfModel::kSingleTrack).
///
/// A car file gives one radius per wheel, but tyre wear, pressure and temperature move each by 1-2 %. To
/// the filter a wheel 1.5 % small reads 1.5 % fast: at 25 m/s that is 0.4 m/s of slip it does not
/// expect, which the SR map explains as grip and the heading update as vx, and vy follows (the
/// randomised cars of the benchmark, wheel radii +-2 %). Only the radii's ratios are observable from the
/// wheels and IMUs (the speed's own scale is not: the same speed with all four radii 1 % larger reads
/// 1 % slower everywhere), so this estimates each wheel's speed reading relative to the four's mean.
///
/// A sample is taken where every wheel's speed along its heading is known to well under 1 %: near straight
/// (small yaw rate and steering angle), light torques (the SR map's slip ratio small), no braking (the
/// friction brakes' torque is not on the bus), above a least speed, every wheel healthy. Then wheel i reads
/// s_i = omega_i R_i / (1 + SR_i) against the speed the state gives it, e_i (vx - r y_i, turned by its
/// steering angle), and rho_i = (s_i / e_i) / mean_j (s_j / e_j) is its reading's scale relative to the
/// others'. Each scale c_i is the mean of the rho_i sampled so far, then (after tau_s of sampled time)
/// their exponential mean over tau_s, and the filter uses R_i / c_i as the wheel's rolling radius. A sample
/// with any rho_i further than max_rel from 1 (a spinning or locking wheel, a sensor fault) is not taken,
/// so c_i stays within 1 +- max_rel.
///
/// What the learning cannot see is the speed's own scale: the four radii's mean error against the car
/// file's, which every wheel-speed estimate (the filter's, the network's, the fused one) carries alike, a
/// 1 % larger mean radius reading every speed 1 % slow. speed_scale_std() gives the relative std that leaves
/// on the velocity: if each wheel's radius is off by an independent error of std sigma_w, the mean of the
/// four is off by sigma_w / 2, and sigma_w is what the learnt scales' spread shows (before prior_s of samples,
/// blended from the configured prior); a common error (wear or pressure alike on all four, which no spread
/// shows) is added as configured. On randomised cars (radii +-2 % per wheel) the fused vx error's mean
/// followed minus the radii's mean offset (correlation -0.94 over 31 drives; tools/train/README.md, "Stop 31").

#include <array>
#include <cmath>
#include <cstdint>

#include "velest/estimation/samples.hpp"
#include "velest/platform/realtime.hpp"

namespace velest::estimation {

/// When and how fast the wheels' relative radii are learnt (the app's `[mkf] wheel_radius_*` keys).
struct WheelRadiusConfig {
  double tau_s{10.0};               ///< time constant, in sampled time (s); 0: off (the car file's radii)
  double max_rel{0.04};             ///< largest |reading scale - 1| taken or estimated
  double min_speed_m_s{8.0};        ///< below this a wheel's speed resolution is too coarse
  double max_yaw_rate_rad_s{0.15};  ///< near straight: the wheels' paths differ by less than the radii
  double max_steer_rad{0.03};
  double max_force_ratio{0.2};  ///< |T / (R D Fz)| of every wheel: slip ratio near zero
  /// Least ax (m/s^2) is -this: the friction brakes' torque is not on the bus, so a braking wheel's slip is
  /// unknown; under power the torques are the inverters', whose slip the SR map gives
  double max_decel_m_s2{1.0};
  /// Each wheel's radius error (relative, 1 std) before any sample: tyre wear, pressure and temperature
  double prior_rel{0.01};
  /// Sampled time (s) over which the prior gives way to the learnt scales' spread (the first samples set
  /// the scales, whose spread then overstates the radii's by the readings' noise: the safe side)
  double prior_s{0.5};
  /// The four radii's common error (relative, 1 std), which the spread cannot show: 0 for radii measured
  /// on the car as it runs, more for tyres worn or pressured unlike when they were measured
  double common_rel{0.0};
};

/// The relative scales c_i of the wheels' speed readings (1: the car file's radius is right).
class WheelRadiusEstimate {
 public:
  explicit WheelRadiusEstimate(const WheelRadiusConfig& c = {}) noexcept : cfg_{c} { reset(); }

  void reset() noexcept {
    scale_.fill(1.0);
    samples_ = 0;
    sampled_s_ = 0.0;
  }

  /// One sample: each wheel's speed reading along its heading (m/s, with the car file's radius and the
  /// SR map's slip removed) and the speed the state gives it (m/s, > 0), over dt seconds. The caller
  /// checks the driving conditions (WheelRadiusConfig); this checks the readings. True: taken.
  VELEST_RT bool observe(const std::array<double, kNumWheels>& reading_m_s,
                         const std::array<double, kNumWheels>& expected_m_s, double dt) noexcept {
    if (!(cfg_.tau_s > 0.0) || !(dt > 0.0)) {
      return false;
    }
    std::array<double, kNumWheels> q{};
    double mean = 0.0;
    for (std::size_t i = 0; i < kNumWheels; ++i) {
      if (!(expected_m_s[i] > 0.0) || !std::isfinite(reading_m_s[i])) {
        return false;
      }
      q[i] = reading_m_s[i] / expected_m_s[i];
      mean += 0.25 * q[i];
    }
    if (!(mean > 0.0)) {
      return false;
    }
    for (double& v : q) {
      v /= mean;
      if (!(std::fabs(v - 1.0) <= cfg_.max_rel)) {
        return false;
      }
    }
    // The mean of the samples so far until there are tau_s of them, then an exponential mean over tau_s: the
    // first straight sets the scales, later ones follow wear and temperature.
    const double a = std::fmax(dt / (cfg_.tau_s + dt), 1.0 / static_cast<double>(samples_ + 1));
    for (std::size_t i = 0; i < kNumWheels; ++i) {
      scale_[i] += a * (q[i] - scale_[i]);
    }
    ++samples_;
    sampled_s_ += dt;
    return true;
  }

  /// The relative std of the speed's scale that the radii leave (file comment): sqrt(common_rel^2 +
  /// sigma_w^2 / 4), sigma_w^2 the learnt scales' spread sum (c_i - 1)^2 / 3, blended with prior_rel^2 by
  /// the sampled time until prior_s of it (learning off: the prior alone).
  [[nodiscard]] VELEST_RT double speed_scale_std() const noexcept {
    double spread2 = 0.0;
    for (const double c : scale_) {
      spread2 += (c - 1.0) * (c - 1.0);
    }
    spread2 /= static_cast<double>(kNumWheels - 1);
    const double w = !(cfg_.tau_s > 0.0) ? 0.0 : cfg_.prior_s > 0.0 ? std::fmin(1.0, sampled_s_ / cfg_.prior_s) : 1.0;
    const double wheel2 = w * spread2 + (1.0 - w) * cfg_.prior_rel * cfg_.prior_rel;
    return std::sqrt(cfg_.common_rel * cfg_.common_rel + wheel2 / static_cast<double>(kNumWheels));
  }

  /// Wheel i's reading relative to the four's mean: its rolling radius is the car file's / scale(i).
  [[nodiscard]] double scale(std::size_t i) const noexcept { return scale_[i]; }
  [[nodiscard]] const std::array<double, kNumWheels>& scales() const noexcept { return scale_; }
  [[nodiscard]] std::uint64_t samples() const noexcept { return samples_; }
  [[nodiscard]] double sampled_s() const noexcept { return sampled_s_; }
  [[nodiscard]] const WheelRadiusConfig& config() const noexcept { return cfg_; }

 private:
  WheelRadiusConfig cfg_;
  std::array<double, kNumWheels> scale_{};
  std::uint64_t samples_{0};
  double sampled_s_{0.0};
};

}  // namespace velest::estimation
