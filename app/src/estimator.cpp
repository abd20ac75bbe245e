#include "velest/app/estimator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "velest/nn/mirror_average.hpp"
#include "velest/nn/weights.hpp"

namespace velest::app {

using estimation::TimeNs;
using nn::Output;
using nn::Signal;

namespace {

constexpr double kGate1Dof = 10.828;  ///< chi-square, 1 degree of freedom, probability 0.999

// The network's inputs of a frozen IMU from the other, healthy one; true if it did.
VELEST_RT bool substitute_from_healthy_imu(const estimation::MixedKalmanFilter& mkf, nn::SignalFrame& s) noexcept {
  using estimation::MkfSensor;
  using estimation::SensorHealth;
  constexpr auto& kImu = nn::kImuSignals;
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

// One silent wheel's network inputs from its axle partner (network_inputs()
// in estimator.hpp says how); the wheel it substituted, or -1.
VELEST_RT int substitute_missing_wheel(const estimation::ZohFrame& f, const estimation::VehicleGeometry& g,
                                       TimeNs max_age_ns, nn::SignalFrame& s) noexcept {
  constexpr auto& kSpeed = nn::kWheelSpeedSignals;
  constexpr auto& kTorque = nn::kWheelTorqueSignals;
  const auto fresh = [max_age_ns](TimeNs age) { return age <= max_age_ns; };
  std::size_t missing = estimation::kNumWheels;
  for (std::size_t w = 0; w < estimation::kNumWheels; ++w) {
    if (!fresh(f.wheel[w].age_ns)) {
      if (missing != estimation::kNumWheels) {
        return -1;  // two or more silent
      }
      missing = w;
    }
  }
  if (missing == estimation::kNumWheels) {
    return -1;
  }
  if (!f.wheel[missing].valid()) {
    // Never heard: silent once each other wheel has been heard for longer than max_age_ns (what a heard wheel
    // may go without a frame); until then it may merely be late (the inverters' first frames come in any order).
    for (std::size_t w = 0; w < estimation::kNumWheels; ++w) {
      if (w != missing && f.t_ns - f.wheel[w].first_t_ns <= max_age_ns) {
        return -1;
      }
    }
  }
  double r = 0.0;
  int imus = 0;
  for (std::size_t i = 0; i < estimation::kNumImus; ++i) {
    const float yaw = s[nn::index(nn::kImuSignals[i][nn::kImuYawRate])];
    if (fresh(f.imu[i].age_ns) && std::isfinite(yaw)) {
      r += static_cast<double>(yaw);
      ++imus;
    }
  }
  const std::size_t partner = missing ^ 1U;  // FL<->FR, RL<->RR
  const float partner_speed = s[nn::index(kSpeed[partner])];
  const float partner_torque = s[nn::index(kTorque[partner])];
  if (imus == 0 || !std::isfinite(partner_speed) || !std::isfinite(partner_torque)) {
    return -1;
  }
  r /= static_cast<double>(imus);
  double delta = 0.0;
  if (missing < 2) {  // a front wheel: along its steered heading
    const float steer = s[nn::index(Signal::steering_angle)];
    if (!fresh(f.steering.age_ns) || !std::isfinite(steer)) {
      return -1;
    }
    delta = static_cast<double>(steer);
  }
  const double dy = g.wheel_m[missing].y - g.wheel_m[partner].y;
  const double v = static_cast<double>(partner_speed) * g.wheel_radius_m[partner] - r * dy * std::cos(delta);
  s[nn::index(kSpeed[missing])] = static_cast<float>(v / g.wheel_radius_m[missing]);
  s[nn::index(kTorque[missing])] = partner_torque;
  return static_cast<int>(missing);
}

}  // namespace

const char* policy_name(OutputPolicy p) noexcept {
  switch (p) {
    case OutputPolicy::kMkf:
      return "mkf";
    case OutputPolicy::kGru:
      return "gru";
    case OutputPolicy::kGruWithFallback:
      return "gru_with_mkf_fallback";
    case OutputPolicy::kFused:
      return "fused";
  }
  return "?";
}

std::optional<OutputPolicy> parse_policy(const std::string& s) noexcept {
  for (const auto p : kOutputPolicies) {
    if (s == policy_name(p)) {
      return p;
    }
  }
  return std::nullopt;
}

std::string policy_names(const char* sep) {
  std::string out;
  for (const auto p : kOutputPolicies) {
    out += (out.empty() ? "" : sep) + std::string{policy_name(p)};
  }
  return out;
}

InputSubstitution network_inputs(const estimation::ZohFrame& f, const estimation::MixedKalmanFilter& mkf,
                                 const EstimatorConfig& config, nn::SignalFrame& out) noexcept {
  fill_signals(f, out);
  InputSubstitution done;
  // The IMU first: a wheel's substitute takes the yaw rate from the IMU inputs.
  done.imu = config.gru_substitute_frozen_imu && substitute_from_healthy_imu(mkf, out);
  if (config.gru_substitute_missing_wheel) {
    done.wheel = substitute_missing_wheel(f, mkf.geometry(), config.gru_max_input_age_ns, out);
  }
  return done;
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
      {Signal::optical_vx, K::kOpticalVelocity, 0, 0},
      {Signal::optical_vy, K::kOpticalVelocity, 0, 1},
      {Signal::gnss_vx, K::kGnssVelocity, 0, 0},
      {Signal::gnss_vy, K::kGnssVelocity, 0, 1},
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
  // A file with more inputs than the 13-input networks take goes to the wider
  // ones; the error of the first shape tried is the one reported.
  const bool wide = spec.inputs.size() > nn::Rnn1::kMaxIn;
  for (int shape = 0; shape < 2; ++shape) {
    std::optional<std::string> err;
    if (precision == GruPrecision::kFloat) {
      err = wide ? (shape == 0 ? try_load(model.emplace<Rnn1AllSignals>()) : try_load(model.emplace<Rnn2AllSignals>()))
                 : (shape == 0 ? try_load(model.emplace<nn::Rnn1>()) : try_load(model.emplace<nn::Rnn2>()));
    } else {
      err = wide ? (shape == 0 ? try_load(model.emplace<FixedRnn1AllSignals>())
                               : try_load(model.emplace<FixedRnn2AllSignals>()))
                 : (shape == 0 ? try_load(model.emplace<nn::FixedRnn1>()) : try_load(model.emplace<nn::FixedRnn2>()));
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

void Estimator::reset_network() noexcept {
  with_network(model_, [](auto& net) { net.reset(); });
}

Estimator::Estimator(const CarConfig& car, const estimation::MkfConfig& mkf, const EstimatorConfig& config,
                     GruModel& model) noexcept
    : config_{config}, frontend_{car}, mkf_{mkf, car.geometry}, model_{model} {
  out_.std_dev.fill(std::numeric_limits<double>::quiet_NaN());
  out_.gru.fill(std::numeric_limits<double>::quiet_NaN());
  out_.gru_std.fill(std::numeric_limits<double>::quiet_NaN());
  constexpr float kLoopRateHz = 1e9F / static_cast<float>(estimation::kGridPeriodNs);
  const float model_rate = with_network(model_, 0.0F, [](const auto& net) { return net.sample_rate_hz(); });
  gru_decimation_ = std::max<std::uint32_t>(1, gru_decimation(model_rate, kLoopRateHz));
  gru_mirror_ =
      config_.gru_mirror_average && with_network(model_, false, [](const auto& net) { return net.mirror_trained(); });
  // A new estimator starts the network from a zero hidden state, as training
  // does (the model may have run before, e.g. in another pipeline).
  reset_network();
}

void Estimator::reset() noexcept {
  ++counters_.resets;
  zoh_.reset();
  mkf_.reset();
  reset_network();
  signals_ = {};
  gru_out_ = {};
  gru_var_ = {};
  last_network_ = NetworkUpdate::kNone;
  fused_into_ = {};
  gated_run_ = {};
  gru_valid_steps_ = 0;
  gru_stale_run_ = 0;
  gru_recovering_ = 0;
  gru_wheel_substituted_ = false;
  gru_has_ = {};
  cycle_ = 0;
  out_ = Estimate{};
  out_.std_dev.fill(std::numeric_limits<double>::quiet_NaN());
  out_.gru.fill(std::numeric_limits<double>::quiet_NaN());
  out_.gru_std.fill(std::numeric_limits<double>::quiet_NaN());
}

bool Estimator::gru_inputs_fresh(const estimation::ZohFrame& f, int substituted_wheel) const noexcept {
  const auto inputs = with_network(model_, std::span<const Signal>{}, [](const auto& net) { return net.inputs(); });
  const auto wheel_age = [&f, substituted_wheel](int w) {
    return w == substituted_wheel ? TimeNs{0} : f.wheel[static_cast<std::size_t>(w)].age_ns;
  };
  for (const Signal s : inputs) {
    TimeNs limit = config_.gru_max_input_age_ns;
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
        age = wheel_age(0);
        break;
      case Signal::torque_fr:
      case Signal::wheel_speed_fr:
        age = wheel_age(1);
        break;
      case Signal::torque_rl:
      case Signal::wheel_speed_rl:
        age = wheel_age(2);
        break;
      case Signal::torque_rr:
      case Signal::wheel_speed_rr:
        age = wheel_age(3);
        break;
      case Signal::steering_angle:
        // A frozen sensor (the MKF's freeze test) holds a value as old as its first repeat.
        age = mkf_.health(estimation::MkfSensor::kSteering) == estimation::SensorHealth::kFrozen ? estimation::kNeverNs
                                                                                                 : f.steering.age_ns;
        break;
      case Signal::optical_vx:
      case Signal::optical_vy:
        age = f.velocity[estimation::index(estimation::VelocitySource::kOptical)].age_ns;
        limit = config_.gru_max_velocity_age_ns;
        break;
      case Signal::gnss_vx:
      case Signal::gnss_vy:
        age = f.velocity[estimation::index(estimation::VelocitySource::kGnss)].age_ns;
        limit = config_.gru_max_velocity_age_ns;
        break;
    }
    if (age > limit) {
      return false;
    }
  }
  return true;
}

NetworkUpdate Estimator::fuse_network(bool fresh) noexcept {
  const bool has_variance = with_network(model_, false, [](const auto& net) { return net.has_variance(); });
  NetworkUpdate result = NetworkUpdate::kNotReady;
  fused_into_.fill(false);
  estimation::StateObservation obs{};
  bool any = false;
  if (out_.gru_ran && has_variance && gru_valid_steps_ > config_.gru_warmup_steps) {
    result = fresh ? NetworkUpdate::kApplied : NetworkUpdate::kStaleInput;
  }
  if (result == NetworkUpdate::kApplied && config_.gru_input_range_margin >= 0.0F) {
    const float margin = config_.gru_input_range_margin;
    const auto outside = with_network(model_, std::optional<Signal>{}, [this, margin](const auto& net) {
      return net.outside_training_range(signals_, margin);
    });
    if (outside) {
      out_.gru_outside = *outside;
      result = NetworkUpdate::kOutOfRange;
    }
  }
  // Per fused state: its predicted std within its bound, and the gate: is
  // the network's value consistent with the filter's, given the network's own
  // predicted variance (not the inflated one, which only sets how far one
  // update may move the state)? Chi-square at 0.999 for one degree of
  // freedom, each state on its own, so that a network whose vx the wheels
  // contradict can still bring its vy. With fused_reacquire_after > 0, after
  // that many network steps in a row that the gate rejected a state, the next
  // one goes to the filter (whose own gate, with the inflated variance, still
  // applies): a filter that drifted while the network was out is then not
  // locked out of it, at the price that a wrong network can capture the
  // filter (off by default: see EstimatorConfig::fused_reacquire_after).
  if (result == NetworkUpdate::kApplied) {
    bool high = false;
    bool gated = false;
    bool unverifiable = false;
    const estimation::Covariance& P = mkf_.covariance();
    const estimation::State& x = mkf_.state();
    for (std::size_t i = 0; i < nn::kOutputCount; ++i) {
      obs.value[i] = std::numeric_limits<double>::quiet_NaN();
      obs.variance[i] = std::numeric_limits<double>::quiet_NaN();
      if (!config_.fused_outputs[i] || !gru_has_[i]) {
        continue;
      }
      const double sd = out_.gru_std[i];
      if (!(sd <= config_.gru_max_std[i])) {  // NaN too
        high = true;
        continue;
      }
      const auto j = static_cast<Eigen::Index>(i);
      // A filter that knows next to nothing of the state yet (its std above
      // fused_filter_max_std, e.g. vy before the car moves) cannot check the
      // network: the first update would set the state and the gate would
      // accept whatever follows. Such a state waits until the filter knows it.
      if (!(P(j, j) <= config_.fused_filter_max_std[i] * config_.fused_filter_max_std[i])) {
        unverifiable = true;
        continue;
      }
      const double var = std::max(sd * sd, 1e-12);
      const double gate_sd = std::min(sd, config_.fused_gate_max_std[i]);
      const double nu = out_.gru[i] - x(j);
      if (!(nu * nu <= kGate1Dof * (P(j, j) + std::max(gate_sd * gate_sd, 1e-12)))) {
        if (config_.fused_reacquire_after == 0 || gated_run_[i] < config_.fused_reacquire_after) {
          ++gated_run_[i];
          gated = true;
          continue;
        }
        ++counters_.fused_reacquired;
      }
      gated_run_[i] = 0;
      obs.value[i] = out_.gru[i];
      obs.variance[i] = var * config_.fused_variance_inflation[i];
      any = true;
    }
    if (!any) {
      result = gated ? NetworkUpdate::kGated : high ? NetworkUpdate::kHighVariance : NetworkUpdate::kNotReady;
    } else {
      const estimation::UpdateResult r = mkf_.update_observation(obs);
      if (r.applied()) {
        for (std::size_t i = 0; i < nn::kOutputCount; ++i) {
          fused_into_[i] = std::isfinite(obs.value[i]);
        }
      }
      result = r.applied()                                      ? NetworkUpdate::kApplied
               : r.outcome == estimation::UpdateOutcome::kGated ? NetworkUpdate::kGated
                                                                : NetworkUpdate::kNotReady;
    }
    if (high) {
      ++counters_.fused_state_high_variance;
    }
    if (gated) {
      ++counters_.fused_state_gated;
    }
    if (unverifiable) {
      ++counters_.fused_state_unverifiable;
    }
  }
  switch (result) {
    case NetworkUpdate::kApplied:
      ++counters_.fused_applied;
      break;
    case NetworkUpdate::kGated:
      ++counters_.fused_gated;
      break;
    case NetworkUpdate::kStaleInput:
      ++counters_.fused_stale_input;
      break;
    case NetworkUpdate::kOutOfRange:
      ++counters_.fused_out_of_range;
      break;
    case NetworkUpdate::kHighVariance:
      ++counters_.fused_high_variance;
      break;
    case NetworkUpdate::kNotReady:
    case NetworkUpdate::kNone:
      ++counters_.fused_not_ready;
      break;
  }
  return result;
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
    const InputSubstitution sub = network_inputs(f, mkf_, config_, signals_);
    counters_.gru_imu_substituted += sub.imu ? 1U : 0U;
    counters_.gru_wheel_substituted += sub.wheel >= 0 ? 1U : 0U;
    gru_wheel_substituted_ = sub.wheel >= 0;
    out_.gru_ran = with_network(model_, false, [this, &gru_has](auto& net) {
      for (const Output o : net.outputs()) {
        gru_has[nn::index(o)] = true;
      }
      return nn::step_network(net, signals_, gru_mirror_, gru_out_, gru_var_);
    });
    if (out_.gru_ran) {
      ++counters_.gru_steps;
      ++gru_valid_steps_;
    } else {
      ++counters_.gru_refused_input;
    }
    fresh = gru_inputs_fresh(f, sub.wheel);
    // After n network steps on a held (stale) input, the hidden state has
    // integrated n steps of a frozen reading: the network is treated as
    // stale for as many fresh steps again (at most its warm-up) while its
    // state forgets them. All four inverters silent for 5 s, then back:
    // the first fresh output was 1.2 m/s off in vx, fused at a std of 0.25.
    if (!fresh) {
      ++counters_.gru_stale_input;
      gru_stale_run_ = std::min(gru_stale_run_ + 1, config_.gru_warmup_steps);
      gru_recovering_ = gru_stale_run_;
    } else {
      if (gru_stale_run_ >= config_.gru_warmup_steps) {
        // Blind for a warm-up or longer: start its state over from zero (as
        // after a gap), so that it warms up as from the start of a drive.
        reset_network();
      }
      gru_stale_run_ = 0;
      if (gru_recovering_ > 0) {
        --gru_recovering_;
        ++counters_.gru_recovering;
        fresh = false;
      }
    }
  }
  if (gru_cycle) {
    for (std::size_t i = 0; i < nn::kOutputCount; ++i) {
      constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
      out_.gru[i] = gru_has[i] ? static_cast<double>(gru_out_[i]) : kNaN;
      const double var = static_cast<double>(gru_var_[i]);
      const double k = gru_wheel_substituted_ ? config_.gru_substituted_std_factor : 1.0;
      out_.gru_std[i] = gru_has[i] && std::isfinite(var) && var >= 0.0 ? k * std::sqrt(var) : kNaN;
    }
    out_.gru_usable = out_.gru_ran && fresh && gru_valid_steps_ > config_.gru_warmup_steps;
    // The fused policy: the network's outputs enter the MKF once per network step.
    if (config_.policy == OutputPolicy::kFused) {
      last_network_ = has_gru() ? fuse_network(fresh) : NetworkUpdate::kNone;
      out_.mkf = {m.vx_m_s, m.vy_m_s, m.yaw_rate_rad_s, m.ax_m_s2, m.ay_m_s2};  // republished by the update
    }
  }
  out_.network = config_.policy == OutputPolicy::kFused ? last_network_ : NetworkUpdate::kNone;
  out_.fused_into = fused_into_;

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
      // The network's own predicted std; NaN (sent as "unknown") for a
      // weights file without a variance head, never a made-up figure.
      out_.std_dev[i] = gru_has[i] ? out_.gru_std[i] : m.std_dev[i];
    }
  };
  // A std other than its source's (below): the valid bit follows it, as the MKF's own follows its std (a
  // narrower one cannot make a state the MKF has not validated valid).
  const auto set_std = [this](std::size_t i, double sd) noexcept {
    out_.std_dev[i] = sd;
    out_.valid[i] = out_.valid[i] && sd < mkf_.config().validity.max_std[i];
  };
  switch (config_.policy) {
    case OutputPolicy::kMkf:
      send_mkf();
      break;
    case OutputPolicy::kGru:
      send_gru();
      break;
    case OutputPolicy::kFused:
      // One estimate: the MKF's, with the network's update in it when it passed.
      send_mkf();
      if (mkf_valid && last_network_ == NetworkUpdate::kApplied) {
        out_.source = drivers::EstimatorSource::kFused;
      }
      // A state the network's value went into is reported no more certain
      // than the network itself. The filter's covariance takes the network's
      // 200 updates a second as independent, but its errors are correlated
      // over seconds (a braking phase, a corner), so repeated updates add
      // little information and the posterior std collapses below the error
      // (held-out vx: 52% within 1 std, 78% within 2). Whatever the
      // correlation, a fusion of two estimates cannot honestly claim more
      // than the better input (covariance intersection); the filter follows
      // the network where it is the better one, so its std is the floor. The
      // valid bit follows the std so floored. (With fused_variance_inflation's
      // factors the posterior is the larger at most steps: without the floor
      // the 40 tuning drives' fused vy is 1 point less often within 1 std, 80 %
      // against 81 %; tools/eval/README.md, "The fused std's calibration".)
      // fused_std_network's states (vx) take the network's std whatever the
      // posterior's: there the posterior is wider than the fused error where
      // it is small.
      for (std::size_t i = 0; i < nn::kOutputCount; ++i) {
        const double sd = out_.gru_std[i];
        if (fused_into_[i] && (sd > out_.std_dev[i] || (config_.fused_std_network[i] && std::isfinite(sd)))) {
          set_std(i, sd);
        }
      }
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
  // Whatever the source, its speed has the scale of the wheels' radii, whose common error no estimator
  // here observes (a car 1 % off in mean radius: every vx 1 % off); the std says so. The filter's own
  // std leaves it out, as it is common to the network's and the filter's speed and so cannot weigh them.
  const double k = m.speed_scale_std;
  out_.speed_scale_std = k;
  for (const Output o : {Output::vx, Output::vy}) {
    const std::size_t i = nn::index(o);
    const double sd = out_.std_dev[i];
    const double scale = k * out_.value[i];
    if (std::isfinite(sd) && std::isfinite(scale)) {
      set_std(i, std::sqrt(sd * sd + scale * scale));
    }
  }
  return out_;
}

}  // namespace velest::app
