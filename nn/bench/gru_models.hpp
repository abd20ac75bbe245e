#pragma once
// The networks the GRU benchmarks and counts run: random weights of the
// paper's shapes, and the Eigen GRU that stands in for RTNeural (whose source
// cannot be fetched here; within 10% of RTNeural ModelT's instructions at
// every flag set measured, shared/notes/measured-here.md).
#include <Eigen/Core>
#include <random>
#include <span>

#include "velest/nn/features.hpp"
#include "velest/nn/weights.hpp"

namespace velest::nn::bench {

/// A spec of the paper's 13 inputs and 5 outputs, layers `hidden`, weights uniform in +-0.3.
inline ModelSpec random_spec(std::span<const std::size_t> hidden, Activation act, unsigned seed = 42) {
  std::mt19937 rng{seed};
  std::uniform_real_distribution<float> u{-0.3F, 0.3F};
  ModelSpec s;
  s.activation = act;
  s.leaky_slope = 0.2F;
  s.sample_rate_hz = 200.0F;
  s.inputs.assign(kPaperFeatures.begin(), kPaperFeatures.end());
  for (const auto& o : kOutputs) {
    s.outputs.push_back(o.output);
  }
  s.input_mean.assign(13, 0.1F);
  s.input_std.assign(13, 2.0F);
  s.output_mean.assign(5, 0.0F);
  s.output_std.assign(5, 1.0F);
  std::size_t in = 13;
  for (const std::size_t h : hidden) {
    GruLayerWeights l;
    l.input_size = in;
    l.hidden_size = h;
    for (auto* v : {&l.w_ih, &l.w_hh, &l.b_ih, &l.b_hh}) {
      const std::size_t n = v == &l.w_ih ? 3 * h * in : (v == &l.w_hh ? 3 * h * h : 3 * h);
      for (std::size_t i = 0; i < n; ++i) {
        v->push_back(u(rng));
      }
    }
    s.layers.push_back(l);
    in = h;
  }
  for (std::size_t i = 0; i < 5 * in; ++i) {
    s.dense_w.push_back(u(rng));
  }
  s.dense_b.assign(5, 0.0F);
  return s;
}

// The "plain Eigen fixed-size matrices" GRU of shared/notes/measured-here.md,
// written the obvious way. Eigen uses FMA where the target has it (x86-64-v3,
// aarch64); this is the speed to meet, not a numerical reference.
struct EigenGru {
  Eigen::Matrix<float, 192, 13> wi = Eigen::Matrix<float, 192, 13>::Random() * 0.3F;
  Eigen::Matrix<float, 192, 64> wh = Eigen::Matrix<float, 192, 64>::Random() * 0.3F;
  Eigen::Matrix<float, 192, 1> bi = Eigen::Matrix<float, 192, 1>::Random() * 0.3F;
  Eigen::Matrix<float, 192, 1> bh = Eigen::Matrix<float, 192, 1>::Random() * 0.3F;
  Eigen::Matrix<float, 5, 64> wd = Eigen::Matrix<float, 5, 64>::Random() * 0.3F;
  Eigen::Matrix<float, 5, 1> bd = Eigen::Matrix<float, 5, 1>::Zero();
  Eigen::Matrix<float, 64, 1> h = Eigen::Matrix<float, 64, 1>::Zero();
  void forward(const Eigen::Matrix<float, 13, 1>& x, Eigen::Matrix<float, 5, 1>& y) noexcept {
    const Eigen::Matrix<float, 192, 1> gi = wi * x + bi;
    const Eigen::Matrix<float, 192, 1> gh = wh * h + bh;
    const Eigen::Matrix<float, 128, 1> rz = (gi.head<128>() + gh.head<128>()).array().logistic().matrix();
    const Eigen::Matrix<float, 64, 1> n =
        (gi.tail<64>().array() + rz.head<64>().array() * gh.tail<64>().array()).tanh().matrix();
    h = ((1.0F - rz.tail<64>().array()) * n.array() + rz.tail<64>().array() * h.array()).matrix();
    y = wd * h + bd;
  }
};

}  // namespace velest::nn::bench
