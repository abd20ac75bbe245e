#pragma once
/// @file
/// The lateral tyre model of the single-track MKF (MkfModel::kSingleTrack) as plain functions, so that
/// tests can check them against the simulator's tyre and against finite differences.
///
/// Four wheels at their positions p_i from the CoG, car frame (x forward, y left). Wheel i moves at
/// v_i = [vx - r p_i.y, vy + r p_i.x]; its slip angle is a_i = delta_i - atan2(v_i.y, v_i.x) (the front
/// wheels steer by delta, the rear ones not), so that a positive slip angle gives a positive (leftward)
/// lateral force. The lateral force follows a load-sensitive Magic Formula, reduced by the friction
/// circle for the wheel's longitudinal force T_i / R_i (the inverters' torques); both are rotated into
/// the car frame. The sums give the model's lateral force (m ay) and yaw moment (I_z rdot).

#include <array>
#include <cmath>
#include <cstdint>

#include "velest/estimation/mkf_config.hpp"
#include "velest/estimation/mkf_model.hpp"
#include "velest/estimation/pair_math.hpp"
#include "velest/estimation/vehicle.hpp"
#include "velest/platform/realtime.hpp"

namespace velest::estimation {

/// Peak friction coefficient at normal load fz (N): D (1 + load_sensitivity (fz - Fz0) / Fz0), at least 0.
VELEST_RT inline double peak_friction(const MkfTyreConfig& t, double fz_n) noexcept {
  const double d = t.mf_d * (1.0 + t.load_sensitivity * (fz_n - t.nominal_load_n) / t.nominal_load_n);
  return std::fmax(d, 0.0);
}

/// Pure lateral force (N) of a tyre at slip angle alpha (rad) and normal load fz (N).
VELEST_RT inline double lateral_force(const MkfTyreConfig& t, double alpha_rad, double fz_n) noexcept {
  const double bx = t.mf_b * alpha_rad;
  const double angle = t.mf_c * atan_lane(bx - t.mf_e * (bx - atan_lane(bx)));
  const double shape = t.mf_c <= 2.0 ? sin_lane(angle) : std::sin(angle);  // as TyreForces::at()
  return peak_friction(t, fz_n) * fz_n * shape;
}

/// The tyre maps on a surface of grip g relative to the car file's: D g, B sqrt(g) (MkfTyreConfig::grip_init).
VELEST_RT inline MkfTyreConfig tyre_on_surface(const MkfTyreConfig& t, double grip) noexcept {
  MkfTyreConfig s = t;
  s.mf_d = t.mf_d * grip;
  s.mf_b = t.mf_b * std::sqrt(grip);
  return s;
}
/// The SR map of the single-track model: the paper filter's map with the tyre's longitudinal Magic Formula.
VELEST_RT inline SlipMapConfig single_track_slip_map(const MkfConfig& c) noexcept {
  SlipMapConfig s = c.slip;
  s.mf_b = c.tyre.long_mf_b;
  s.mf_c = c.tyre.long_mf_c;
  s.mf_d = c.tyre.long_mf_d;
  return s;
}
VELEST_RT inline SlipMapConfig slip_map_on_surface(const SlipMapConfig& c, double grip) noexcept {
  SlipMapConfig s = c;
  s.mf_d = c.mf_d * grip;
  s.mf_b = c.mf_b * std::sqrt(grip);
  return s;
}

/// What the tyres of the model exert on the car at a state.
struct TyreBalance {
  double fy_n{0.0};    ///< sum of the lateral (car-frame y) forces (N): the model of m ay
  double mz_nm{0.0};   ///< yaw moment about the CoG (N m): the model of I_z rdot
  double peak_n{0.0};  ///< sum of the wheels' friction limits mu D(Fz) Fz (N)
};

/// The tyres' forces at any (vx, vy, r) for one front road-wheel angle, wheel torques and normal loads:
/// what depends only on those (each wheel's friction limit, its longitudinal force after the friction
/// circle, the share of grip left for the lateral force, the steering rotation) is computed once, so
/// that the sigma points of an unscented update evaluate only the slip angles and the Magic Formula.
/// at() gives bit for bit what tyre_balance() gives (the same operations in the same order).
class TyreForces {
 public:
  VELEST_RT TyreForces(const MkfTyreConfig& t, const VehicleGeometry& g, double delta_rad,
                       const std::array<double, kNumWheels>& torque_nm,
                       const std::array<double, kNumWheels>& fz_n) noexcept
      : b_{t.mf_b}, c_{t.mf_c}, e_{t.mf_e} {
    const double cd = std::cos(delta_rad);
    const double sd = std::sin(delta_rad);
    for (std::size_t i = 0; i < kNumWheels; ++i) {
      Wheel& w = wheel_[i];
      const bool front = is_front(i);
      w.p = g.wheel_m[i];
      w.steer = front ? delta_rad : 0.0;
      w.limit = peak_friction(t, fz_n[i]) * fz_n[i];
      peak_n_ += w.limit;
      w.fx = torque_nm[i] / g.wheel_radius_m[i];
      // Friction circle: the longitudinal force uses part of the grip.
      if (!(std::fabs(w.fx) < w.limit)) {
        w.fx = std::copysign(w.limit, w.fx);
        w.grip_left = Wheel::kNone;
      } else if (w.limit > 0.0) {
        const double q = w.fx / w.limit;
        w.share = std::sqrt(1.0 - q * q);
        w.grip_left = Wheel::kShare;
      }
      w.c = front ? cd : 1.0;
      w.s = front ? sd : 0.0;
    }
    steer_ = {Pair{wheel_[0].steer, wheel_[1].steer}, Pair{wheel_[2].steer, wheel_[3].steer}};
  }

  /// The balance at (vx, vy, r).
  VELEST_RT [[nodiscard]] TyreBalance at(double vx_m_s, double vy_m_s, double r_rad_s) const noexcept {
    return at<1>({vx_m_s}, {vy_m_s}, {r_rad_s})[0];
  }

  /// at<2>() through the best code this CPU runs: on x86-64 GCC builds an x86-64-v3 (AVX2) clone and the
  /// portable one (target_clones; the dynamic linker picks one at load time, never in the cycle), so the
  /// installed build evaluates the pairs as the bench preset does. The same bits either way: only IEEE
  /// +, -, *, / and bit operations, no contraction (-ffp-contract=off). Defined in tyre_model.cpp.
  VELEST_RT [[nodiscard]] std::array<TyreBalance, 2> at_two(const std::array<double, 2>& vx_m_s,
                                                            const std::array<double, 2>& vy_m_s,
                                                            const std::array<double, 2>& r_rad_s) const noexcept;

  /// The balances at N points (vx[k], vy[k], r[k]), each bit for bit at()'s. The wheels' Magic Formulas
  /// run as pairs (front, rear of each point) through atan_pair and sin_pair (pair_math.hpp), stage by
  /// stage over all 2 N pairs: the pairs' chains (a division and three atan, then a sin) are independent,
  /// so the CPU overlaps them; one point's two chains alone leave it waiting on their latency.
  template <std::size_t N>
  VELEST_RT [[nodiscard, gnu::always_inline]] inline std::array<TyreBalance, N> at(
      const std::array<double, N>& vx_m_s, const std::array<double, N>& vy_m_s,
      const std::array<double, N>& r_rad_s) const noexcept {
    constexpr std::size_t kPairs = N * kNumWheels / 2;  // pair q: point q / 2, wheels 2 (q % 2) and 2 (q % 2) + 1
    std::array<Pair, kPairs> u{};
    std::array<Pair, kPairs> v{};
    for (std::size_t q = 0; q < kPairs; ++q) {
      const std::size_t k = q / 2;
      const Wheel& w0 = wheel_[2 * (q % 2)];
      const Wheel& w1 = wheel_[2 * (q % 2) + 1];
      u[q] = Pair{vx_m_s[k] - r_rad_s[k] * w0.p.y, vx_m_s[k] - r_rad_s[k] * w1.p.y};
      v[q] = Pair{vy_m_s[k] + r_rad_s[k] * w0.p.x, vy_m_s[k] + r_rad_s[k] * w1.p.x};
    }
    // The slip angle: atan2(v, u) is atan(v / u) for u > 0 (a wheel rolling forward, nearly always).
    std::array<Pair, kPairs> slip{};
    for (std::size_t q = 0; q < kPairs; ++q) {
      slip[q] = atan_pair(v[q] / u[q]);
    }
    for (std::size_t q = 0; q < kPairs; ++q) {
      for (int j = 0; j < 2; ++j) {
        if (!(u[q][j] > 0.0)) {
          slip[q][j] = std::atan2(v[q][j], u[q][j]);
        }
      }
    }
    std::array<Pair, kPairs> bx{};
    for (std::size_t q = 0; q < kPairs; ++q) {
      bx[q] = Pair{b_, b_} * (steer_[q % 2] - slip[q]);
    }
    std::array<Pair, kPairs> angle{};
    for (std::size_t q = 0; q < kPairs; ++q) {
      angle[q] = bx[q] - Pair{e_, e_} * (bx[q] - atan_pair(bx[q]));
    }
    for (std::size_t q = 0; q < kPairs; ++q) {
      angle[q] = Pair{c_, c_} * atan_pair(angle[q]);
    }
    std::array<Pair, kPairs> shape{};
    for (std::size_t q = 0; q < kPairs; ++q) {
      // |angle| < C pi/2: within sin_pair's [-pi, pi] for C <= 2 (the car file allows [tyre] mf_c up to 5).
      shape[q] = c_ <= 2.0 ? sin_pair(angle[q]) : Pair{std::sin(angle[q][0]), std::sin(angle[q][1])};
    }
    std::array<TyreBalance, N> out{};
    for (std::size_t k = 0; k < N; ++k) {
      TyreBalance& b = out[k];
      b.peak_n = peak_n_;
      for (std::size_t i = 0; i < kNumWheels; ++i) {
        const Wheel& w = wheel_[i];
        double fy = 0.0;
        if (w.grip_left != Wheel::kNone) {
          fy = w.limit * shape[2 * k + i / 2][static_cast<int>(i % 2)];
          if (w.grip_left == Wheel::kShare) {
            fy *= w.share;
          }
        }
        const double fbx = w.fx * w.c - fy * w.s;
        const double fby = w.fx * w.s + fy * w.c;
        b.fy_n += fby;
        b.mz_nm += w.p.x * fby - w.p.y * fbx;
      }
    }
    return out;
  }

 private:
  struct Wheel {
    enum GripLeft : std::uint8_t { kAll, kShare, kNone };  // lateral force whole, times share, none
    Vec2 p{};
    double steer{0.0};
    double limit{0.0};
    double fx{0.0};
    double share{1.0};
    double c{1.0};
    double s{0.0};
    GripLeft grip_left{kAll};
  };
  double b_;
  double c_;
  double e_;
  double peak_n_{0.0};
  std::array<Wheel, kNumWheels> wheel_{};
  std::array<Pair, 2> steer_{};  ///< the wheels' steering angles as pairs: (FL, FR), (RL, RR)
};

/// The tyres' car-frame lateral force and yaw moment at (vx, vy, r) with front road-wheel angle delta,
/// wheel torques (N m, wheel side; 0 for an unknown one) and normal loads (N).
VELEST_RT inline TyreBalance tyre_balance(const MkfTyreConfig& t, const VehicleGeometry& g, double vx_m_s,
                                          double vy_m_s, double r_rad_s, double delta_rad,
                                          const std::array<double, kNumWheels>& torque_nm,
                                          const std::array<double, kNumWheels>& fz_n) noexcept {
  return TyreForces{t, g, delta_rad, torque_nm, fz_n}.at(vx_m_s, vy_m_s, r_rad_s);
}

}  // namespace velest::estimation
