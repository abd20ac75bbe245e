// velest-nn: the C++ side of the training tools.
//   velest-nn names                        the signal/output tables (features.hpp), for the Python side's check
//   velest-nn info MODEL.vnn               what the weights file holds, or why it is refused (exit 1)
//   velest-nn run MODEL.vnn IN.vfeat OUT.vfeat [--fixed] [--once]
//        runs the model over a drive exactly as the app does (float, or the
//        fixed-point network) and writes its outputs as columns named after them,
//        and, for a model with a variance head, std.<output>: the predicted
//        standard deviation of each (the square root of the calibrated variance).
//        A model trained on mirror images (the weights file's flag) runs as the
//        app's default runs it, averaged with its mirror image
//        (nn/mirror_average.hpp); --once: the network alone, once per step.
//        A row whose inputs are not all finite is refused (the app's rule): it
//        repeats the last row's outputs and std, or NaN before the first step.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "velest/nn/feature_file.hpp"
#include "velest/nn/features.hpp"
#include "velest/nn/gru.hpp"
#include "velest/nn/gru_fixed.hpp"
#include "velest/nn/mirror_average.hpp"
#include "velest/nn/weights.hpp"

namespace {

using namespace velest::nn;

int usage() {
  std::fprintf(stderr,
               "usage: velest-nn names | info MODEL.vnn | run MODEL.vnn IN.vfeat OUT.vfeat [--fixed] [--once]\n");
  return 2;
}

// Capacities for the tools: any model of up to 2 layers the formats allow in practice.
using ToolNet1 = GruNetwork<kSignalCount, kOutputCount, 256>;
using ToolNet2 = GruNetwork<kSignalCount, kOutputCount, 128, 128>;
using ToolFixed1 = FixedGruNetwork<kSignalCount, kOutputCount, 256>;
using ToolFixed2 = FixedGruNetwork<kSignalCount, kOutputCount, 128, 128>;

template <typename Net>
int run_with(const ModelSpec& spec, const std::string& model_path, const FeatureTable& in, const std::string& out_path,
             bool once) {
  auto net = std::make_unique<Net>();
  if (auto e = net->load(spec, model_path)) {
    std::fprintf(stderr, "velest-nn: %s\n", e->message.c_str());
    return 1;
  }
  std::vector<std::size_t> cols;
  for (const Signal s : spec.inputs) {
    const auto c = in.column(name(s));
    if (!c) {
      std::fprintf(stderr, "velest-nn: the drive has no column %s, which the model needs\n",
                   std::string{name(s)}.c_str());
      return 1;
    }
    cols.push_back(*c);
  }
  FeatureTable out;
  out.sample_rate_hz = in.sample_rate_hz;
  out.t0_s = in.t0_s;
  out.meta = "model=" + model_path + "\n";
  for (const Output o : spec.outputs) {
    out.columns.push_back({std::string{name(o)}, std::string{unit(o)}});
  }
  const bool with_std = net->has_variance();
  for (const Output o : spec.outputs) {
    if (with_std) {
      out.columns.push_back({"std." + std::string{name(o)}, std::string{unit(o)}});
    }
  }
  const std::size_t n_out = spec.outputs.size();
  std::size_t refused = 0;
  const bool mirror = spec.mirror_trained && !once;
  SignalFrame frame{};
  // By Output. NaN until the first step the network takes: rows before it (inputs not yet finite) have no
  // estimate and no std.
  std::array<float, kOutputCount> y{};
  y.fill(std::numeric_limits<float>::quiet_NaN());
  std::array<float, kOutputCount> var = y;
  std::vector<float> row(with_std ? 2 * n_out : n_out);
  for (std::size_t t = 0; t < in.rows(); ++t) {
    for (std::size_t i = 0; i < cols.size(); ++i) {
      frame[index(spec.inputs[i])] = in.at(t, cols[i]);
    }
    // A refused step writes nothing: its row repeats the last one's estimate and std, as the app holds them.
    refused += step_network(*net, frame, mirror, y, var) ? 0U : 1U;
    for (std::size_t o = 0; o < n_out; ++o) {
      const std::size_t k = index(spec.outputs[o]);
      row[o] = y[k];
      if (with_std) {
        row[n_out + o] = std::sqrt(var[k]);
      }
    }
    out.append_row(row);
  }
  if (auto e = write_feature_file(out_path, out)) {
    std::fprintf(stderr, "velest-nn: %s\n", e->message.c_str());
    return 1;
  }
  std::printf("velest-nn: %zu steps of %s%s; %zu with non-finite inputs refused\n", in.rows(), spec.describe().c_str(),
              mirror ? " (averaged with its mirror image)" : "", refused);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    return usage();
  }
  const std::string_view cmd = argv[1];
  if (cmd == "names" && argc == 2) {
    for (const auto& s : kSignals) {
      std::printf("signal %.*s %.*s\n", static_cast<int>(s.name.size()), s.name.data(), static_cast<int>(s.unit.size()),
                  s.unit.data());
    }
    for (const auto& o : kOutputs) {
      std::printf("output %.*s %.*s\n", static_cast<int>(o.name.size()), o.name.data(), static_cast<int>(o.unit.size()),
                  o.unit.data());
    }
    for (const Signal s : kPaperFeatures) {
      std::printf("paper %.*s\n", static_cast<int>(name(s).size()), name(s).data());
    }
    return 0;
  }
  if ((cmd == "info" && argc == 3) || (cmd == "run" && argc >= 5 && argc <= 7)) {
    ModelSpec spec;
    if (auto e = load_weights_file(argv[2], spec)) {
      std::fprintf(stderr, "velest-nn: %s\n", e->message.c_str());
      return 1;
    }
    if (cmd == "info") {
      std::printf("%s\ninputs:", spec.describe().c_str());
      for (const Signal s : spec.inputs) {
        std::printf(" %.*s", static_cast<int>(name(s).size()), name(s).data());
      }
      std::printf("\noutputs:");
      for (const Output o : spec.outputs) {
        std::printf(" %.*s", static_cast<int>(name(o).size()), name(o).data());
      }
      std::printf("\n");
      if (spec.has_variance) {
        std::printf("variance head, calibration scale:");
        for (const float v : spec.var_scale) {
          std::printf(" %g", static_cast<double>(v));
        }
        std::printf("\n");
      } else {
        std::printf("no variance head (the network gives no uncertainty)\n");
      }
      const bool ranges = spec.version >= 2;
      std::printf("format version %u; %s\n", spec.version,
                  ranges ? "training input ranges recorded" : "no training input ranges");
      return 0;
    }
    bool fixed = false;
    bool once = false;
    for (int k = 5; k < argc; ++k) {
      if (std::strcmp(argv[k], "--fixed") == 0) {
        fixed = true;
      } else if (std::strcmp(argv[k], "--once") == 0) {
        once = true;
      } else {
        return usage();
      }
    }
    FeatureTable in;
    if (auto e = read_feature_file(argv[3], in)) {
      std::fprintf(stderr, "velest-nn: %s\n", e->message.c_str());
      return 1;
    }
    const bool two = spec.layers.size() == 2;
    if (fixed) {
      return two ? run_with<ToolFixed2>(spec, argv[2], in, argv[4], once)
                 : run_with<ToolFixed1>(spec, argv[2], in, argv[4], once);
    }
    return two ? run_with<ToolNet2>(spec, argv[2], in, argv[4], once)
               : run_with<ToolNet1>(spec, argv[2], in, argv[4], once);
  }
  return usage();
}
