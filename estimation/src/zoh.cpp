#include "velest/estimation/zoh.hpp"

#include <cmath>

namespace velest::estimation {

template <class T>
bool ZeroOrderHold::accept(Channel<T>& c, TimeNs t_ns, const T& v, bool finite) noexcept {
  if (!finite) {
    ++stats_.rejected_nonfinite;
    return false;
  }
  if (c.any && t_ns < c.t_ns) {
    ++stats_.rejected_out_of_order;
    return false;
  }
  if (!c.any) {
    c.first_t_ns = t_ns;
  }
  c.value = v;
  c.t_ns = t_ns;
  ++c.count;
  ++c.since_tick;
  c.any = true;
  ++stats_.accepted;
  return true;
}

bool ZeroOrderHold::push(const ImuSample& s) noexcept {
  const std::size_t i = index(s.imu);
  if (i >= kNumImus) {
    ++stats_.rejected_nonfinite;
    return false;
  }
  const bool finite = std::isfinite(s.ax_m_s2) && std::isfinite(s.ay_m_s2) && std::isfinite(s.yaw_rate_rad_s);
  return accept(imu_[i], s.t_ns, ImuReading{s.ax_m_s2, s.ay_m_s2, s.yaw_rate_rad_s}, finite);
}

bool ZeroOrderHold::push(const WheelSample& s) noexcept {
  const std::size_t i = index(s.wheel);
  if (i >= kNumWheels) {
    ++stats_.rejected_nonfinite;
    return false;
  }
  const bool finite = std::isfinite(s.omega_rad_s) && std::isfinite(s.torque_nm);
  return accept(wheel_[i], s.t_ns, WheelReading{s.omega_rad_s, s.torque_nm}, finite);
}

bool ZeroOrderHold::push(const SteeringSample& s) noexcept {
  return accept(steering_, s.t_ns, SteeringReading{s.delta_rad}, std::isfinite(s.delta_rad));
}

bool ZeroOrderHold::push(const VelocitySample& s) noexcept {
  const std::size_t i = index(s.source);
  if (i >= kNumVelocitySources) {
    ++stats_.rejected_nonfinite;
    return false;
  }
  const bool finite = std::isfinite(s.vx_m_s) && std::isfinite(s.vy_m_s);
  return accept(velocity_[i], s.t_ns, VelocityReading{s.vx_m_s, s.vy_m_s}, finite);
}

template <class T>
void ZeroOrderHold::hold(Channel<T>& c, Held<T>& h, TimeNs t_ns) noexcept {
  h.new_samples = c.since_tick;
  c.since_tick = 0;
  h.count = c.count;
  if (!c.any) {
    h.age_ns = kNeverNs;
    return;
  }
  h.value = c.value;
  h.sample_t_ns = c.t_ns;
  h.first_t_ns = c.first_t_ns;
  if (c.t_ns > t_ns) {
    if (h.new_samples > 0) {
      ++stats_.future_stamped;
    }
    h.age_ns = 0;
  } else {
    h.age_ns = t_ns - c.t_ns;
  }
}

const ZohFrame& ZeroOrderHold::tick(TimeNs t_ns) noexcept {
  out_.t_ns = t_ns;
  for (std::size_t i = 0; i < kNumImus; ++i) {
    hold(imu_[i], out_.imu[i], t_ns);
  }
  for (std::size_t i = 0; i < kNumWheels; ++i) {
    hold(wheel_[i], out_.wheel[i], t_ns);
  }
  hold(steering_, out_.steering, t_ns);
  for (std::size_t i = 0; i < kNumVelocitySources; ++i) {
    hold(velocity_[i], out_.velocity[i], t_ns);
  }
  ++stats_.ticks;
  return out_;
}

void ZeroOrderHold::reset() noexcept { *this = ZeroOrderHold{}; }

}  // namespace velest::estimation
