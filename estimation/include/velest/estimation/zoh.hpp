#pragma once
/// @file
/// Zero-order hold of asynchronous sensor samples onto the 200 Hz grid.
///
/// One component for every consumer of sensor data: the app's 200 Hz loop,
/// the MKF, the network's feature extraction and the training tools all see
/// the same held values and the same ages. Independent of any estimator.
///
/// Contract: push() the samples in the order they were received, then call
/// tick(t) for a grid instant t. The frame returned by tick() holds, for every
/// channel, the most recent accepted sample, its age (t minus its timestamp)
/// and how many samples arrived since the previous tick. A sample is rejected
/// (and counted) when a value is NaN/Inf or its timestamp is older than the
/// channel's previous sample. Samples stamped after t (clock skew) are held
/// with age 0 and counted. Storage is inside the object; nothing allocates.

#include <array>
#include <cstdint>
#include <limits>

#include "velest/estimation/samples.hpp"
#include "velest/platform/realtime.hpp"

namespace velest::estimation {

/// The 200 Hz grid: period 5 ms.
inline constexpr TimeNs kGridPeriodNs = 5'000'000;

/// Age reported for a channel that never received a sample.
inline constexpr TimeNs kNeverNs = std::numeric_limits<TimeNs>::max();

struct ImuReading {
  double ax_m_s2{0.0};
  double ay_m_s2{0.0};
  double yaw_rate_rad_s{0.0};
};
struct WheelReading {
  double omega_rad_s{0.0};
  double torque_nm{0.0};
};
struct SteeringReading {
  double delta_rad{0.0};
};
struct VelocityReading {
  double vx_m_s{0.0};
  double vy_m_s{0.0};
};

/// One held channel on the grid.
template <class T>
struct Held {
  T value{};                     ///< the most recent accepted sample's value
  TimeNs sample_t_ns{0};         ///< its timestamp
  TimeNs first_t_ns{0};          ///< the first accepted sample's timestamp since start or reset() (0 before it)
  TimeNs age_ns{kNeverNs};       ///< grid time minus sample time (kNeverNs before the first sample)
  std::uint32_t count{0};        ///< accepted samples since start (wraps)
  std::uint32_t new_samples{0};  ///< accepted samples since the previous tick
  [[nodiscard]] bool valid() const noexcept { return age_ns != kNeverNs; }  ///< a sample was ever held
  [[nodiscard]] bool fresh() const noexcept { return new_samples > 0; }
};

/// Everything held at one grid instant.
struct ZohFrame {
  TimeNs t_ns{0};
  std::array<Held<ImuReading>, kNumImus> imu{};
  std::array<Held<WheelReading>, kNumWheels> wheel{};
  Held<SteeringReading> steering{};
  std::array<Held<VelocityReading>, kNumVelocitySources> velocity{};
};

/// Counters of accepted and rejected samples (all channels together).
struct ZohStats {
  std::uint64_t accepted{0};
  std::uint64_t rejected_nonfinite{0};
  std::uint64_t rejected_out_of_order{0};
  std::uint64_t future_stamped{0};  ///< accepted, but stamped after the tick that consumed them
  std::uint64_t ticks{0};
};

class ZeroOrderHold {
 public:
  /// Each returns true when the sample was accepted.
  VELEST_RT bool push(const ImuSample& s) noexcept;
  VELEST_RT bool push(const WheelSample& s) noexcept;
  VELEST_RT bool push(const SteeringSample& s) noexcept;
  VELEST_RT bool push(const VelocitySample& s) noexcept;

  /// Samples the held values at grid instant t_ns; the returned reference stays valid until the next tick().
  VELEST_RT const ZohFrame& tick(TimeNs t_ns) noexcept;

  [[nodiscard]] const ZohFrame& frame() const noexcept { return out_; }
  [[nodiscard]] const ZohStats& stats() const noexcept { return stats_; }

  /// Forgets every sample (back to the state after construction).
  void reset() noexcept;

 private:
  template <class T>
  struct Channel {
    T value{};
    TimeNs t_ns{0};
    TimeNs first_t_ns{0};
    std::uint32_t count{0};
    std::uint32_t since_tick{0};
    bool any{false};
  };
  template <class T>
  bool accept(Channel<T>& c, TimeNs t_ns, const T& v, bool finite) noexcept;
  template <class T>
  void hold(Channel<T>& c, Held<T>& h, TimeNs t_ns) noexcept;

  std::array<Channel<ImuReading>, kNumImus> imu_{};
  std::array<Channel<WheelReading>, kNumWheels> wheel_{};
  Channel<SteeringReading> steering_{};
  std::array<Channel<VelocityReading>, kNumVelocitySources> velocity_{};
  ZohFrame out_{};
  ZohStats stats_{};
};

}  // namespace velest::estimation
