// velest-eval-run: runs the MKF (baseline or reference mode) over a candump log
// of a drive and writes the estimate of every 5 ms grid step as CSV.
//
//   velest-eval-run [--config app/config/fs-car.toml] [--mode baseline|reference]
//                   [--model paper|single_track] [--truth drive.truth.csv] [--out est.csv] drive.log
//
// --model: the MKF's vehicle model. Default: the configuration's [mkf] model (single_track) in baseline
// mode, and the paper's filter in reference mode, so that the reference targets the networks are
// trained on stay the paper's pipeline bit for bit.
//
// With --truth, the grid starts at the truth file's t0, so rows line up with its 200 Hz rows.
#include <cstdio>
#include <cstring>
#include <string>

#include "eval_runner.hpp"

namespace {

int usage() {
  std::fputs(
      "usage: velest-eval-run [--config FILE] [--mode baseline|reference] [--model paper|single_track]\n"
      "                       [--truth TRUTH.csv] [--out OUT.csv] DRIVE.log\n",
      stderr);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  namespace ve = velest::eval;
  std::string config = std::string(VELEST_SOURCE_DIR) + "/app/config/fs-car.toml";
  std::string mode = "baseline";
  std::string model;
  std::string truth;
  std::string out_path = "-";
  std::string log;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](std::string& dst) {
      if (i + 1 >= argc) {
        return false;
      }
      dst = argv[++i];
      return true;
    };
    bool ok = true;
    if (a == "--config") {
      ok = value(config);
    } else if (a == "--mode") {
      ok = value(mode);
    } else if (a == "--model") {
      ok = value(model);
    } else if (a == "--truth") {
      ok = value(truth);
    } else if (a == "--out") {
      ok = value(out_path);
    } else if (!a.empty() && a[0] == '-') {
      ok = false;
    } else {
      log = a;
    }
    if (!ok) {
      return usage();
    }
  }
  if (log.empty() || (mode != "baseline" && mode != "reference") ||
      (!model.empty() && model != "paper" && model != "single_track")) {
    return usage();
  }
  ve::RunOptions opt;
  opt.log_path = log;
  opt.mkf.mode = mode == "reference" ? velest::estimation::MkfMode::kReference : velest::estimation::MkfMode::kBaseline;
  if (const std::string err = ve::read_config(config, opt); !err.empty()) {
    std::fprintf(stderr, "velest-eval-run: %s\n", err.c_str());
    return 1;
  }
  if (model.empty() && mode == "reference") {
    model = "paper";
  }
  if (!model.empty()) {
    opt.mkf.model =
        model == "paper" ? velest::estimation::MkfModel::kPaper : velest::estimation::MkfModel::kSingleTrack;
  }
  if (!truth.empty()) {
    opt.t0_unix_s = ve::read_truth_t0(truth);
    if (!opt.t0_unix_s) {
      std::fprintf(stderr, "velest-eval-run: %s: no t0 in the '#' header lines\n", truth.c_str());
      return 1;
    }
  }
  std::FILE* out = out_path == "-" ? stdout : std::fopen(out_path.c_str(), "w");
  if (out == nullptr) {
    std::fprintf(stderr, "velest-eval-run: %s: cannot create\n", out_path.c_str());
    return 1;
  }
  ve::RunSummary s;
  const std::string err = ve::run_drive(opt, out, s);
  const bool write_ok = (out == stdout ? std::fflush(out) : std::fclose(out)) == 0;
  if (!err.empty()) {
    std::fprintf(stderr, "velest-eval-run: %s\n", err.c_str());
    return 1;
  }
  if (!write_ok) {
    std::fprintf(stderr, "velest-eval-run: %s: write failed\n", out_path.c_str());
    return 1;
  }
  namespace es = velest::estimation;
  const auto& w = s.mkf.update[static_cast<std::size_t>(es::MkfUpdate::kWheel)];
  const auto& ty = s.mkf.update[static_cast<std::size_t>(es::MkfUpdate::kTyre)];
  std::fprintf(stderr,
               "velest-eval-run: %s: %llu records (%llu malformed lines, %llu decode errors, %llu unknown ids), %llu "
               "steps; wheel updates %llu applied %llu gated; tyre updates %llu applied %llu gated; resets %llu; zoh "
               "rejected %llu\n",
               log.c_str(), static_cast<unsigned long long>(s.records),
               static_cast<unsigned long long>(s.malformed_lines), static_cast<unsigned long long>(s.decode_errors),
               static_cast<unsigned long long>(s.unknown_ids), static_cast<unsigned long long>(s.steps),
               static_cast<unsigned long long>(w.applied), static_cast<unsigned long long>(w.gated),
               static_cast<unsigned long long>(ty.applied), static_cast<unsigned long long>(ty.gated),
               static_cast<unsigned long long>(s.mkf.resets),
               static_cast<unsigned long long>(s.zoh.rejected_nonfinite) +
                   static_cast<unsigned long long>(s.zoh.rejected_out_of_order));
  return 0;
}
