#pragma once
/// @file
/// The mirror average: a network trained on the drives' left-right mirror images too (weights.hpp's
/// kWeightsFlagMirror, train.py --augment-mirror) runs on a frame and, on its second hidden state
/// (swap_state()), on the frame's mirror image (features.hpp's mirrored()). Its estimate is the mean of
/// the two, the mirror image's outputs mirrored back (mirror_sign()), and its variance the two Gaussians'
/// mixture's: the mean of the two heads' variances plus (a - b)^2 / 4, so it widens where they disagree.
/// The one definition for the app (app::EstimatorConfig::gru_mirror_average) and `velest-nn run`, which
/// both call step_network(); tools/train/calibrate.py computes the same in PyTorch.

#include <array>

#include "velest/nn/features.hpp"
#include "velest/platform/realtime.hpp"

namespace velest::nn {

/// One step of `net` (GruNetwork or FixedGruNetwork) on `frame` and its mirror image: the mean into `out`
/// and the mixture's variance into `var` (both indexed by Output; the model's outputs written, the others
/// untouched; NaN variances without a variance head). False, with nothing written and neither state
/// moved, when an input is not finite or nothing is loaded.
template <class Net>
[[nodiscard]] VELEST_RT bool step_mirror_average(Net& net, const SignalFrame& frame,
                                                 std::array<float, kOutputCount>& out,
                                                 std::array<float, kOutputCount>& var) noexcept {
  std::array<float, kOutputCount> a{};
  if (!net.step(frame, a)) {
    return false;
  }
  std::array<float, kOutputCount> va{};
  net.variance_by_output(va);
  std::array<float, kOutputCount> b{};
  std::array<float, kOutputCount> vb{};
  net.swap_state();
  const bool ran = net.step(mirrored(frame), b);  // the same values, so finite as well
  net.variance_by_output(vb);
  net.swap_state();
  for (const Output o : net.outputs()) {
    const std::size_t i = index(o);
    const float bi = mirror_sign(o) * b[i];
    out[i] = ran ? 0.5F * (a[i] + bi) : a[i];
    var[i] = ran ? 0.5F * (va[i] + vb[i]) + 0.25F * (a[i] - bi) * (a[i] - bi) : va[i];
  }
  return true;
}

/// One step as the app and `velest-nn run` take it: averaged with the mirror image when `mirror_average`
/// (the caller's choice, for a network whose mirror_trained() is true), else the network once, its heads'
/// variances into `var`. False, with nothing written, when the step is refused (as step_mirror_average).
template <class Net>
[[nodiscard]] VELEST_RT bool step_network(Net& net, const SignalFrame& frame, bool mirror_average,
                                          std::array<float, kOutputCount>& out,
                                          std::array<float, kOutputCount>& var) noexcept {
  if (mirror_average) {
    return step_mirror_average(net, frame, out, var);
  }
  if (!net.step(frame, out)) {
    return false;
  }
  net.variance_by_output(var);
  return true;
}

}  // namespace velest::nn
