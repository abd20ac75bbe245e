#pragma once
/// @file
/// From decoded CAN messages to the estimators' inputs. The ONE place where
/// bus units become estimator units (motor rpm and motor torque become
/// wheel-side rad/s and N m through the gear ratio): the app's 200 Hz loop,
/// `velest replay` and the feature extraction for training (tools/features)
/// all go through it, so training and deployment cannot disagree.

#include "velest/app/car.hpp"
#include "velest/drivers/codec.hpp"
#include "velest/drivers/velest_db.hpp"
#include "velest/estimation/zoh.hpp"
#include "velest/nn/features.hpp"
#include "velest/platform/realtime.hpp"

namespace velest::app {

/// What a message was to the estimators.
enum class InputKind : std::uint8_t { kSensor, kReference, kNotAnInput };

class SensorFrontend {
 public:
  explicit SensorFrontend(const CarConfig& car) noexcept;

  /// Converts `msg`, received at `t_ns`, and pushes it into `zoh`. Velocity
  /// sensors are pushed too: the reference MKF uses them, the baseline MKF
  /// never reads them, and a network reads them where its weights file names
  /// them as inputs (nn::Signal::optical_vx ... gnss_vy).
  VELEST_RT InputKind push(const drivers::Message& msg, estimation::TimeNs t_ns,
                           estimation::ZeroOrderHold& zoh) noexcept;

 private:
  double rpm_to_wheel_rad_s_;
  double motor_to_wheel_torque_;
};

/// A raw frame through the app's whole input path: decoded with the car's
/// layout (decode errors counted per frame), then SensorFrontend::push(). For
/// the tools that must read a log exactly as the Estimator does.
class FrameInput {
 public:
  /// `layout` must outlive the input.
  FrameInput(const drivers::CanLayout& layout, const CarConfig& car) noexcept : decoder_{layout}, frontend_{car} {}

  VELEST_RT InputKind push(const drivers::CanFrame& frame, estimation::TimeNs t_ns,
                           estimation::ZeroOrderHold& zoh) noexcept {
    const drivers::DecodeResult r = decoder_.decode(frame);
    return r.ok() ? frontend_.push(r.message, t_ns, zoh) : InputKind::kNotAnInput;
  }
  [[nodiscard]] const drivers::Decoder& decoder() const noexcept { return decoder_; }

 private:
  drivers::Decoder decoder_;
  SensorFrontend frontend_;
};

/// Every network signal from a held frame; NaN where the sensor never reported.
VELEST_RT void fill_signals(const estimation::ZohFrame& f, nn::SignalFrame& out) noexcept;

}  // namespace velest::app
