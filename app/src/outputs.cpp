#include "velest/app/outputs.hpp"

#include <algorithm>
#include <cmath>

#include "velest/nn/kernel.hpp"

// The DBC's NnKernel values are nn::Kernel's (drivers/velest.dbc VAL_ 1044 nn_kernel), and the ident's
// 2-bit family (VAL_ 1042 nn_kernel) has the first four of them.
static_assert(static_cast<int>(velest::drivers::NnKernel::kReference) ==
                  static_cast<int>(velest::nn::Kernel::reference) &&
              static_cast<int>(velest::drivers::NnKernel::kSse2) == static_cast<int>(velest::nn::Kernel::sse2) &&
              static_cast<int>(velest::drivers::NnKernel::kAvx2) == static_cast<int>(velest::nn::Kernel::avx2) &&
              static_cast<int>(velest::drivers::NnKernel::kNeon) == static_cast<int>(velest::nn::Kernel::neon) &&
              static_cast<int>(velest::drivers::NnKernel::kAvx512) == static_cast<int>(velest::nn::Kernel::avx512));
static_assert(
    static_cast<int>(velest::drivers::NnKernelFamily::kReference) ==
        static_cast<int>(velest::drivers::NnKernel::kReference) &&
    static_cast<int>(velest::drivers::NnKernelFamily::kSse2) == static_cast<int>(velest::drivers::NnKernel::kSse2) &&
    static_cast<int>(velest::drivers::NnKernelFamily::kAvx2) == static_cast<int>(velest::drivers::NnKernel::kAvx2) &&
    static_cast<int>(velest::drivers::NnKernelFamily::kNeon) == static_cast<int>(velest::drivers::NnKernel::kNeon));

namespace velest::app {
namespace {

using estimation::MkfSensor;
using estimation::SensorHealth;

// Saturating narrowing for counters and times (the DBC fields are modulo-free maxima).
template <class T>
constexpr T sat(std::uint64_t v) noexcept {
  constexpr auto kMax = static_cast<std::uint64_t>(std::numeric_limits<T>::max());
  return static_cast<T>(std::min(v, kMax));
}

float f(double v) noexcept { return static_cast<float>(v); }

// The ident's 2-bit kernel family: AVX-512 is of the AVX2 family (VELEST_DIAG_NETWORK_RUN names it).
drivers::NnKernelFamily family_of(nn::Kernel k) noexcept {
  return k == nn::Kernel::avx512 ? drivers::NnKernelFamily::kAvx2 : static_cast<drivers::NnKernelFamily>(k);
}

// NaN (no uncertainty from the source) is sent as the field's maximum: "unknown, assume large".
float std_or_max(double v, float max) noexcept { return std::isfinite(v) ? static_cast<float>(v) : max; }

}  // namespace

void OutputEncoder::estimate(const Estimate& e, std::array<drivers::CanFrame, kEstimateFrames>& out) noexcept {
  using nn::Output;
  const auto v = [&e](Output o) { return e.value[nn::index(o)]; };
  const auto ok = [&e](Output o) { return e.valid[nn::index(o)]; };
  const auto sd = [&e](Output o) { return e.std_dev[nn::index(o)]; };

  drivers::EstimateVelocity vel{};
  vel.vx_mps = f(v(Output::vx));
  vel.vy_mps = f(v(Output::vy));
  vel.yaw_rate_radps = f(v(Output::yaw_rate));
  vel.vx_valid = ok(Output::vx);
  vel.vy_valid = ok(Output::vy);
  vel.yaw_rate_valid = ok(Output::yaw_rate);
  // Alive counters from the cycle's grid index: a period the loop skipped
  // shows to receivers as a counter jump, and a capture of the bus tells
  // which instant each estimate belongs to.
  const auto cycle = static_cast<std::uint64_t>(e.t_ns / estimation::kGridPeriodNs);
  out[0] = enc_.encode(vel, cycle);

  drivers::EstimateAcceleration acc{};
  acc.ax_mps2 = f(v(Output::ax));
  acc.ay_mps2 = f(v(Output::ay));
  acc.ax_valid = ok(Output::ax);
  acc.ay_valid = ok(Output::ay);
  acc.source = e.source;
  out[1] = enc_.encode(acc, cycle);

  drivers::EstimateStd s{};
  s.vx_std_mps = std_or_max(sd(Output::vx), 2.55F);
  s.vy_std_mps = std_or_max(sd(Output::vy), 2.55F);
  s.yaw_rate_std_radps = std_or_max(sd(Output::yaw_rate), 0.255F);
  s.ax_std_mps2 = std_or_max(sd(Output::ax), 5.1F);
  s.ay_std_mps2 = std_or_max(sd(Output::ay), 5.1F);
  s.source = e.source;
  out[2] = enc_.encode(s, cycle);
}

void OutputEncoder::diagnostics(const Estimator& est, const DiagnosticsInput& in, std::uint64_t sequence,
                                std::array<drivers::CanFrame, kDiagnosticsFrames>& out) noexcept {
  drivers::DiagTiming t{};
  t.exec_time_max_us = sat<std::uint16_t>(in.timing.compute_max_us);
  t.wakeup_latency_max_us = sat<std::uint16_t>(in.timing.latency_max_us);
  t.deadline_misses = sat<std::uint8_t>(static_cast<std::uint64_t>(in.timing.late_ticks) + in.timing.skipped_periods);
  t.loop_state = in.loop_state;
  out[0] = enc_.encode(t, sequence);

  const auto& mkf = est.mkf();
  const auto ok = [&mkf](MkfSensor s) { return mkf.health(s) == SensorHealth::kOk; };
  drivers::DiagStatus st{};
  st.imu1_ok = ok(MkfSensor::kImu1);
  st.imu2_ok = ok(MkfSensor::kImu2);
  st.inverter_fl_ok = ok(MkfSensor::kWheelFL);
  st.inverter_fr_ok = ok(MkfSensor::kWheelFR);
  st.inverter_rl_ok = ok(MkfSensor::kWheelRL);
  st.inverter_rr_ok = ok(MkfSensor::kWheelRR);
  st.steering_ok = ok(MkfSensor::kSteering);
  st.decode_errors = sat<std::uint16_t>(in.decode_errors);
  st.bus_errors = sat<std::uint16_t>(in.bus_errors);
  st.ring_overflows = static_cast<std::uint16_t>(std::min<std::uint64_t>(in.ring_overflows, 4095));
  out[1] = enc_.encode(st, sequence);

  drivers::DiagIdent id{};
  id.model_id = in.model_id;
  id.config_id = in.config_id;
  id.estimator = est.estimate().source;
  id.nn_kernel = family_of(nn::selected_kernel());
  out[2] = enc_.encode(id, sequence);

  const EstimatorCounters& c = est.counters();
  drivers::DiagNetwork net{};
  net.gated = sat<std::uint16_t>(c.fused_state_gated);
  net.out_of_range = sat<std::uint16_t>(c.fused_out_of_range);
  net.high_variance = sat<std::uint16_t>(c.fused_state_high_variance);
  net.state = est.estimate().network;
  out[3] = enc_.encode(net, sequence);

  drivers::DiagNetworkRun run{};
  run.nn_kernel = static_cast<drivers::NnKernel>(nn::selected_kernel());
  run.nn_precision = in.nn_precision;
  run.wheel_substituted = sat<std::uint16_t>(c.gru_wheel_substituted);
  run.imu_substituted = sat<std::uint16_t>(c.gru_imu_substituted);
  out[4] = enc_.encode(run, sequence);
}

}  // namespace velest::app
