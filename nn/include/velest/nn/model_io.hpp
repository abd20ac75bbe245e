#pragma once
/// @file
/// A network's interface as its weights file gives it, the same for the float network (gru.hpp) and the
/// fixed-point one (gru_fixed.hpp), which differ only in what happens between the normalised inputs and the
/// outputs before de-normalisation:
/// - its inputs and outputs (Signal, Output) in the file's order: where each comes from in the app's signal
///   frame and where each goes in its output array;
/// - the normalisation: input (x - mean) / std, output y std + mean;
/// - the sample rate it was trained at and the inputs' training ranges (uncertainty.hpp's InputRange).
/// NetworkFront is the part of both networks' interfaces built on it alone: a step from the app's signal frame,
/// the variances by output, the training-range check and the accessors.

#include <algorithm>
#include <array>
#include <cstddef>
#include <optional>
#include <span>

#include "velest/nn/features.hpp"
#include "velest/nn/uncertainty.hpp"
#include "velest/nn/weights.hpp"
#include "velest/platform/realtime.hpp"

namespace velest::nn::detail {

template <std::size_t MaxIn, std::size_t MaxOut>
class ModelIo {
 public:
  /// From a weights file whose architecture check_architecture() has passed (at most MaxIn inputs, MaxOut
  /// outputs).
  void load(const ModelSpec& spec) noexcept {
    n_in_ = spec.inputs.size();
    n_out_ = spec.outputs.size();
    std::copy(spec.inputs.begin(), spec.inputs.end(), inputs_.begin());
    std::copy(spec.outputs.begin(), spec.outputs.end(), outputs_.begin());
    for (std::size_t i = 0; i < n_in_; ++i) {
      mean_[i] = spec.input_mean[i];
      std_[i] = spec.input_std[i];
    }
    for (std::size_t o = 0; o < n_out_; ++o) {
      out_mean_[o] = spec.output_mean[o];
      out_std_[o] = spec.output_std[o];
    }
    sample_rate_hz_ = spec.sample_rate_hz;
    mirror_trained_ = spec.mirror_trained;
    range_.load(spec);
  }

  /// The network's raw inputs (file order, the first n_in() written) from the app's signal frame.
  VELEST_RT void gather(const SignalFrame& frame, std::array<float, MaxIn>& raw) const noexcept {
    for (std::size_t i = 0; i < n_in_; ++i) {
      raw[i] = frame[index(inputs_[i])];
    }
  }
  /// Outputs in file order into `by_output` (indexed by Output); the others untouched.
  VELEST_RT void scatter(const std::array<float, MaxOut>& y,
                         std::array<float, kOutputCount>& by_output) const noexcept {
    for (std::size_t o = 0; o < n_out_; ++o) {
      by_output[index(outputs_[o])] = y[o];
    }
  }

  /// Input i normalised, (raw - mean) / std (not finite for a non-finite input).
  [[nodiscard]] VELEST_RT float normalised(const std::array<float, MaxIn>& raw, std::size_t i) const noexcept {
    return (raw[i] - mean_[i]) / std_[i];
  }
  /// Output o in its units from the network's normalised value.
  [[nodiscard]] VELEST_RT float denormalised(float y, std::size_t o) const noexcept {
    return y * out_std_[o] + out_mean_[o];
  }

  /// The first of the frame's inputs outside its training range widened by `margin` of the range at each end,
  /// or nullopt (all inside, or the file records no ranges).
  [[nodiscard]] VELEST_RT std::optional<Signal> outside_training_range(const SignalFrame& frame,
                                                                       float margin) const noexcept {
    std::array<float, MaxIn> raw{};
    gather(frame, raw);
    const int i = range_.first_outside(raw, margin);
    return i < 0 ? std::nullopt : std::optional<Signal>{inputs_[static_cast<std::size_t>(i)]};
  }

  [[nodiscard]] std::size_t n_in() const noexcept { return n_in_; }
  [[nodiscard]] std::size_t n_out() const noexcept { return n_out_; }
  [[nodiscard]] bool has_input_ranges() const noexcept { return range_.known(); }
  [[nodiscard]] std::span<const Signal> inputs() const noexcept { return {inputs_.data(), n_in_}; }
  [[nodiscard]] std::span<const Output> outputs() const noexcept { return {outputs_.data(), n_out_}; }
  [[nodiscard]] float sample_rate_hz() const noexcept { return sample_rate_hz_; }
  /// The file says the network was trained on the mirror images too (weights.hpp's kWeightsFlagMirror).
  [[nodiscard]] bool mirror_trained() const noexcept { return mirror_trained_; }

 private:
  std::array<float, MaxIn> mean_{}, std_{};
  std::array<float, MaxOut> out_mean_{}, out_std_{};
  InputRange<MaxIn> range_;
  std::size_t n_in_ = 0, n_out_ = 0;
  float sample_rate_hz_ = 0.0F;
  bool mirror_trained_ = false;
  std::array<Signal, MaxIn> inputs_{};
  std::array<Output, MaxOut> outputs_{};
};

/// The interface the float and fixed-point networks share (CRTP): everything between the app's signal frame
/// and the network's file-order arrays. Net provides forward(raw, out) (false: refused, state kept) and
/// variance(var), both in file order, and sets loaded_ and io_ in its load().
template <class Net, std::size_t MaxIn, std::size_t MaxOut>
class NetworkFront {
 public:
  /// One time step from the app's signal frame; writes the model's outputs
  /// into `by_output` (indexed by Output) and leaves the others untouched.
  /// False (nothing written) when an input is not finite or nothing is loaded.
  [[nodiscard]] VELEST_RT bool step(const SignalFrame& frame, std::array<float, kOutputCount>& by_output) noexcept {
    std::array<float, MaxIn> raw{};
    io_.gather(frame, raw);
    std::array<float, MaxOut> y{};
    if (!static_cast<Net&>(*this).forward(raw, y)) {
      return false;
    }
    io_.scatter(y, by_output);
    return true;
  }

  /// As Net::variance() (the last forward()'s outputs), into `by_output` (indexed by Output); the others
  /// untouched.
  VELEST_RT void variance_by_output(std::array<float, kOutputCount>& by_output) const noexcept {
    std::array<float, MaxOut> v{};
    static_cast<const Net&>(*this).variance(v);
    io_.scatter(v, by_output);
  }

  /// The first of the frame's network inputs outside its training range
  /// widened by `margin` of the range at each end, or nullopt (all inside,
  /// or the file records no ranges).
  [[nodiscard]] VELEST_RT std::optional<Signal> outside_training_range(const SignalFrame& frame,
                                                                       float margin) const noexcept {
    return io_.outside_training_range(frame, margin);
  }

  [[nodiscard]] bool has_input_ranges() const noexcept { return io_.has_input_ranges(); }
  [[nodiscard]] bool loaded() const noexcept { return loaded_; }
  [[nodiscard]] std::span<const Signal> inputs() const noexcept { return io_.inputs(); }
  [[nodiscard]] std::span<const Output> outputs() const noexcept { return io_.outputs(); }
  [[nodiscard]] float sample_rate_hz() const noexcept { return io_.sample_rate_hz(); }
  /// Trained on the mirror images too (weights.hpp's kWeightsFlagMirror).
  [[nodiscard]] bool mirror_trained() const noexcept { return io_.mirror_trained(); }

 protected:
  ModelIo<MaxIn, MaxOut> io_;
  bool loaded_ = false;
};

}  // namespace velest::nn::detail
