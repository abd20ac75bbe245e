#include "velest/app/estimator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "velest/nn/weights.hpp"

namespace velest::app {

using estimation::TimeNs;
using nn::Output;
using nn::Signal;

namespace {

// The network's inputs of a frozen IMU from the other, healthy one; true if it did.
VELEST_RT bool substitute_from_healthy_imu(const estimation::MixedKalmanFilter& mkf, nn::SignalFrame& s) noexcept {
  using estimation::MkfSensor;
  using estimation::SensorHealth;
  constexpr std::array<std::array<Signal, 3>, 2> kImu{{{Signal::imu1_ax, Signal::imu1_ay, Signal::imu1_yaw_rate},
                                                       {Signal::imu2_ax, Signal::imu2_ay, Signal::imu2_yaw_rate}}};
  const std::array<SensorHealth, 2> h{mkf.health(MkfSensor::kImu1), mkf.health(MkfSensor::kImu2)};
  for (std::size_t frozen = 0; frozen < 2; ++frozen) {
    const std::size_t other = 1 - frozen;
    if (h[frozen] == SensorHealth::kFrozen && h[other] == SensorHealth::kOk) {
      for (std::size_t i = 0; i < 3; ++i) {
        s[nn::index(kImu[frozen][i])] = s[nn::index(kImu[other][i])];
      }
      return true;
    }
  }
  return false;
}

}  // namespace

bool network_inputs(const estimation::ZohFrame& f, const estimation::MixedKalmanFilter& mkf, bool substitute_frozen_imu,
                    nn::SignalFrame& out) noexcept {
  fill_signals(f, out);
  return substitute_frozen_imu && substitute_from_healthy_imu(mkf, out);
}

std::uint32_t gru_decimation(float model_rate_hz, float loop_rate_hz) noexcept {
  if (!(model_rate_hz > 0.0F) || !(loop_rate_hz > 0.0F)) {
    return 0;
  }
  const float ratio = loop_rate_hz / model_rate_hz;
  const float n = std::round(ratio);
  if (n < 1.0F || std::fabs(ratio - n) > 1e-3F * n) {
    return 0;
  }
  return static_cast<std::uint32_t>(n);
}

nn::SignalSet signals_of(const drivers::CanLayout& input) noexcept {
  struct Where {
    Signal signal;
    drivers::MessageKind kind;
    std::uint8_t instance;
    std::size_t field;  // canonical signal index of the message (velest_db.hpp field order)
  };
  using K = drivers::MessageKind;
  static constexpr std::array<Where, nn::kSignalCount> kWhere{{
      {Signal::imu1_ax, K::kImu1, 0, 0},
      {Signal::imu1_ay, K::kImu1, 0, 1},
      {Signal::imu1_yaw_rate, K::kImu1, 0, 2},
      {Signal::imu2_ax, K::kImu2, 0, 0},
      {Signal::imu2_ay, K::kImu2, 0, 1},
      {Signal::imu2_yaw_rate, K::kImu2, 0, 2},
      {Signal::torque_fl, K::kInverter, 0, 1},
      {Signal::torque_fr, K::kInverter, 1, 1},
      {Signal::torque_rl, K::kInverter, 2, 1},
      {Signal::torque_rr, K::kInverter, 3, 1},
      {Signal::wheel_speed_fl, K::kInverter, 0, 0},
      {Signal::wheel_speed_fr, K::kInverter, 1, 0},
      {Signal::wheel_speed_rl, K::kInverter, 2, 0},
      {Signal::wheel_speed_rr, K::kInverter, 3, 0},
      {Signal::steering_angle, K::kSteering, 0, 0},
  }};
  nn::SignalSet out;
  for (const Where& w : kWhere) {
    const int row = input.index_of(w.kind, w.instance);
    if (row >= 0 && input.messages[static_cast<std::size_t>(row)].signals[w.field].present) {
      out.insert(w.signal);
    }
  }
  return out;
}

std::optional<std::string> load_gru(const std::string& path, float rate_hz, GruModel& model, GruPrecision precision,
                                    nn::SignalSet available) {
  model = std::monostate{};
  nn::ModelSpec spec;
  if (const auto err = nn::load_weights_file(path, spec)) {
    return err->message;
  }
  // A model trained at a rate that divides the loop's (100 Hz in a 200 Hz loop)
  // steps every n-th cycle; its inputs are then the zero-order hold at exactly
  // the instants velest-features sampled at that rate.
  float model_rate_hz = rate_hz;
  if (const std::uint32_t n = gru_decimation(spec.sample_rate_hz, rate_hz); n > 1) {
    model_rate_hz = spec.sample_rate_hz;
  }
  if (const auto err = nn::check_runnable(spec, available, model_rate_hz, path)) {
    return err->message;
  }
  const auto try_load = [&](auto& net) -> std::optional<std::string> {
    if (const auto err = net.load(spec, path)) {
      return err->message;
    }
    return std::nullopt;
  };
  // The first network shape that accepts the file.
  std::optional<std::string> first_error;
  for (int shape = 0; shape < 2; ++shape) {
    std::optional<std::string> err;
    if (precision == GruPrecision::kFloat) {
      err = shape == 0 ? try_load(model.emplace<nn::Rnn1>()) : try_load(model.emplace<nn::Rnn2>());
    } else {
      err = shape == 0 ? try_load(model.emplace<nn::FixedRnn1>()) : try_load(model.emplace<nn::FixedRnn2>());
    }
    if (!err) {
      return std::nullopt;
    }
    if (!first_error) {
      first_error = err;
    }
  }
  model = std::monostate{};
  return first_error;
}

Estimator::Estimator(const CarConfig& car, const estimation::MkfConfig& mkf, const EstimatorConfig& config,
                     GruModel& model) noexcept
    : config_{config}, frontend_{car}, mkf_{mkf, car.geometry}, model_{model} {
  out_.std_dev.fill(std::numeric_limits<double>::quiet_NaN());
  out_.gru.fill(std::numeric_limits<double>::quiet_NaN());
  constexpr float kLoopRateHz = 1e9F / static_cast<float>(estimation::kGridPeriodNs);
  const float model_rate = std::visit(
      [](const auto& net) -> float {
        if constexpr (std::is_same_v<std::decay_t<decltype(net)>, std::monostate>) {
          return 0.0F;
        } else {
          return net.sample_rate_hz();
        }
      },
      model_);
  gru_decimation_ = std::max<std::uint32_t>(1, gru_decimation(model_rate, kLoopRateHz));
  // A new estimator starts the network from a zero hidden state, as training
  // does (the model may have run before, e.g. in another pipeline).
  std::visit(
      [](auto& net) {
        if constexpr (!std::is_same_v<std::decay_t<decltype(net)>, std::monostate>) {
          net.reset();
        }
      },
      model_);
}

void Estimator::reset() noexcept {
  ++counters_.resets;
  zoh_.reset();
  mkf_.reset();
  std::visit(
      [](auto& net) {
        if constexpr (!std::is_same_v<std::decay_t<decltype(net)>, std::monostate>) {
          net.reset();
        }
      },
      model_);
  signals_ = {};
  gru_out_ = {};
  gru_valid_steps_ = 0;
  gru_has_ = {};
  cycle_ = 0;
  out_ = Estimate{};
  out_.std_dev.fill(std::numeric_limits<double>::quiet_NaN());
  out_.gru.fill(std::numeric_limits<double>::quiet_NaN());
}

bool Estimator::gru_inputs_fresh(const estimation::ZohFrame& f) const noexcept {
  const auto inputs = std::visit(
      [](const auto& net) -> std::span<const Signal> {
        if constexpr (std::is_same_v<std::decay_t<decltype(net)>, std::monostate>) {
          return {};
        } else {
          return net.inputs();
        }
      },
      model_);
  const TimeNs limit = config_.gru_max_input_age_ns;
  for (const Signal s : inputs) {
    TimeNs age = estimation::kNeverNs;
    switch (s) {
      case Signal::imu1_ax:
      case Signal::imu1_ay:
      case Signal::imu1_yaw_rate:
        age = f.imu[0].age_ns;
        break;
      case Signal::imu2_ax:
      case Signal::imu2_ay:
      case Signal::imu2_yaw_rate:
        age = f.imu[1].age_ns;
        break;
      case Signal::torque_fl:
      case Signal::wheel_speed_fl:
        age = f.wheel[0].age_ns;
        break;
      case Signal::torque_fr:
      case Signal::wheel_speed_fr:
        age = f.wheel[1].age_ns;
        break;
      case Signal::torque_rl:
      case Signal::wheel_speed_rl:
        age = f.wheel[2].age_ns;
        break;
      case Signal::torque_rr:
      case Signal::wheel_speed_rr:
        age = f.wheel[3].age_ns;
        break;
      case Signal::steering_angle:
        age = f.steering.age_ns;
        break;
    }
    if (age > limit) {
      return false;
    }
  }
  return true;
}

const Estimate& Estimator::step(TimeNs t_ns) noexcept {
  ++counters_.steps;
  const estimation::ZohFrame& f = zoh_.tick(t_ns);
  mkf_.step(f);
  const estimation::MkfEstimate& m = mkf_.estimate();
  out_.t_ns = t_ns;
  out_.mkf = {m.vx_m_s, m.vy_m_s, m.yaw_rate_rad_s, m.ax_m_s2, m.ay_m_s2};

  // The network, every gru_decimation_-th cycle (its own rate); in between
  // its last outputs and usability hold.
  const bool gru_cycle = cycle_ % gru_decimation_ == 0;
  ++cycle_;
  bool fresh = false;
  std::array<bool, nn::kOutputCount>& gru_has = gru_has_;
  if (gru_cycle) {
    out_.gru_ran = false;
    gru_has.fill(false);
  }
  if (has_gru() && gru_cycle) {
    if (network_inputs(f, mkf_, config_.gru_substitute_frozen_imu, signals_)) {
      ++counters_.gru_imu_substituted;
    }
    out_.gru_ran = std::visit(
        [this, &gru_has](auto& net) -> bool {
          if constexpr (std::is_same_v<std::decay_t<decltype(net)>, std::monostate>) {
            return false;
          } else {
            for (const Output o : net.outputs()) {
              gru_has[nn::index(o)] = true;
            }
            return net.step(signals_, gru_out_);
          }
        },
        model_);
    if (out_.gru_ran) {
      ++counters_.gru_steps;
      ++gru_valid_steps_;
    } else {
      ++counters_.gru_refused_input;
    }
    fresh = gru_inputs_fresh(f);
    if (!fresh) {
      ++counters_.gru_stale_input;
    }
  }
  if (gru_cycle) {
    for (std::size_t i = 0; i < nn::kOutputCount; ++i) {
      out_.gru[i] = gru_has[i] ? static_cast<double>(gru_out_[i]) : std::numeric_limits<double>::quiet_NaN();
    }
    out_.gru_usable = out_.gru_ran && fresh && gru_valid_steps_ > config_.gru_warmup_steps;
  }

  // Selection.
  const bool mkf_valid = m.initialised;
  const auto send_mkf = [&] {
    out_.source = mkf_valid ? drivers::EstimatorSource::kMkf : drivers::EstimatorSource::kNone;
    out_.value = out_.mkf;
    out_.valid = m.valid;
    for (std::size_t i = 0; i < nn::kOutputCount; ++i) {
      out_.std_dev[i] = m.std_dev[i];
    }
  };
  const auto send_gru = [&] {
    // A network that estimates only some states: the others are the MKF's,
    // and the source says so (kFused), never a plain kGru.
    bool all = true;
    for (const bool h : gru_has) {
      all = all && h;
    }
    out_.source = all ? drivers::EstimatorSource::kGru : drivers::EstimatorSource::kFused;
    for (std::size_t i = 0; i < nn::kOutputCount; ++i) {
      out_.value[i] = gru_has[i] ? out_.gru[i] : out_.mkf[i];
      out_.valid[i] = gru_has[i] ? out_.gru_usable : m.valid[i];
      // The network gives no uncertainty of its own (the paper's stated
      // limitation): report NaN rather than a made-up figure.
      out_.std_dev[i] = gru_has[i] ? std::numeric_limits<double>::quiet_NaN() : m.std_dev[i];
    }
  };
  switch (config_.policy) {
    case OutputPolicy::kMkf:
      send_mkf();
      break;
    case OutputPolicy::kGru:
      send_gru();
      break;
    case OutputPolicy::kGruWithFallback:
      if (out_.gru_usable) {
        send_gru();
      } else {
        send_mkf();
        if (has_gru()) {
          ++counters_.fallback_to_mkf;
        }
      }
      break;
  }
  return out_;
}

}  // namespace velest::app
