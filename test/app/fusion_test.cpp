// The fused output (issue 14): the network's vx and vy enter the MKF as a
// measurement with their predicted variance, behind the chi-square gate, and
// each fallback trigger (stale input, input outside the training range,
// predicted std above its bound, a network without a variance head) skips the
// update and shows in Estimate::network, the counters and the frames. Runs
// the sample drive (test/data/sim/sample.log) with the committed RNN-1.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "grid_csv.hpp"
#include "sample_drive.hpp"
#include "test_paths.hpp"
#include "velest/app/pipeline.hpp"
#include "velest/app/startup.hpp"
#include "velest/drivers/candump.hpp"
#include "velest/nn/weights.hpp"
#include "velest/platform/alloc_counter.hpp"

namespace {

namespace app = velest::app;
namespace drv = velest::drivers;
namespace est = velest::estimation;
namespace nn = velest::nn;
using est::TimeNs;

using Drive = velest::test::SampleDrive;
const Drive& sample() { return velest::test::sample_drive(); }

using Drop = std::function<bool(const drv::CandumpRecord&, double t_s)>;  // true: drop the frame
using Tune = std::function<void(app::EstimatorConfig&)>;

struct FusionRun {
  std::vector<app::Estimate> est;  // one per truth row
  std::vector<drv::EstimatorSource> std_frame_source;
  std::vector<float> std_frame_vy;
  app::EstimatorCounters counters;
  std::uint64_t allocations{0};
  std::vector<drv::DiagNetwork> diag;  // VELEST_DIAG_NETWORK of each diagnostics cycle
};

// The sample drive up to `until_s` (its end by default).
FusionRun run(app::GruModel& model, app::OutputPolicy policy, const Tune& tune = {}, const Drop& drop = {},
              double until_s = 1e9) {
  const Drive& d = sample();
  std::vector<std::string> errors;
  app::AppConfig cfg = app::load_app_config(app::default_car_file(), errors);
  EXPECT_TRUE(errors.empty());
  cfg.estimator.policy = policy;
  if (tune) {
    tune(cfg.estimator);
  }
  auto pipe = std::make_unique<app::Pipeline>(cfg, model, 0, 0);
  FusionRun r;
  r.est.reserve(d.truth.rows());
  r.std_frame_source.reserve(d.truth.rows());
  r.std_frame_vy.reserve(d.truth.rows());
  std::array<drv::CanFrame, app::kMaxCycleFrames> out{};
  drv::Decoder dec;
  std::size_t next = 0;
  velest::platform::AllocationCounter allocs;
  std::uint64_t excluded = 0;
  for (std::size_t k = 0; k < d.truth.rows() && static_cast<double>(k) * 0.005 <= until_s; ++k) {
    const TimeNs t = d.t0 + static_cast<TimeNs>(k) * est::kGridPeriodNs;
    while (next < d.frames.size() && d.frames[next].timestamp_ns <= t) {
      const drv::CandumpRecord& rec = d.frames[next++];
      if (!drop || !drop(rec, static_cast<double>(rec.timestamp_ns - d.t0) * 1e-9)) {
        pipe->on_frame(rec.frame, rec.timestamp_ns);
      }
    }
    const std::size_t n = pipe->cycle(t, out);
    const std::uint64_t before = allocs.count();  // test bookkeeping is kept out of the count
    if (n == app::kMaxCycleFrames) {
      const auto dn = dec.decode(out[app::kEstimateFrames + 3]);
      if (const auto* m = dn.get<drv::DiagNetwork>()) {
        r.diag.push_back(*m);
      }
    }
    r.est.push_back(pipe->estimator().estimate());
    const auto s = dec.decode(out[2]);
    const auto* sf = s.get<drv::EstimateStd>();
    r.std_frame_source.push_back(sf != nullptr ? sf->source : drv::EstimatorSource::kNone);
    r.std_frame_vy.push_back(sf != nullptr ? sf->vy_std_mps : -1.0F);
    excluded += allocs.count() - before;
  }
  r.allocations = allocs.count() - excluded;
  r.counters = pipe->estimator().counters();
  return r;
}

double rmse(const FusionRun& r, const char* truth_col, std::size_t out_index, double from_s = 2.0) {
  return velest::test::rmse_against_truth(r.est, truth_col, out_index, from_s);
}

std::size_t count(const FusionRun& r, app::NetworkUpdate u, double from_s = 0.0, double to_s = 1e9) {
  std::size_t n = 0;
  for (std::size_t k = 0; k < r.est.size(); ++k) {
    const double t = static_cast<double>(k) * 0.005;
    n += (t >= from_s && t < to_s && r.est[k].network == u) ? 1U : 0U;
  }
  return n;
}

void load(app::GruModel& model, const nn::ModelSpec& spec, const std::string& file) {
  const auto bytes = nn::serialize_weights(spec);
  const std::string path = ::testing::TempDir() + file;
  std::FILE* f = std::fopen(path.c_str(), "wb");
  ASSERT_NE(f, nullptr);
  ASSERT_EQ(std::fwrite(bytes.data(), 1, bytes.size(), f), bytes.size());
  std::fclose(f);
  const auto err = app::load_gru(path, 200.0F, model);
  ASSERT_FALSE(err) << *err;
}

nn::ModelSpec bundled() {
  nn::ModelSpec spec;
  const auto e = nn::load_weights_file(velest::test::source_path("nn/models/rnn1.vnn"), spec);
  EXPECT_FALSE(e) << e->message;
  EXPECT_TRUE(spec.has_variance) << "the committed RNN-1 carries a variance head";
  return spec;
}

// The runs several tests compare with, made once per binary (each is a whole
// replay of the sample drive, minutes under the sanitizers): the MKF alone,
// and the committed RNN-1 fused with the default configuration.
const FusionRun& mkf_alone() {
  static const FusionRun r = [] {
    app::GruModel none;
    return run(none, app::OutputPolicy::kMkf);
  }();
  return r;
}

const FusionRun& bundled_fused() {
  static const FusionRun r = [] {
    app::GruModel model;
    load(model, bundled(), "bundled_fused.vnn");
    return run(model, app::OutputPolicy::kFused);
  }();
  return r;
}

// The fused run's estimate is the MKF's, exactly, whenever no network update entered.
void expect_same_estimates(const FusionRun& a, const FusionRun& b) {
  ASSERT_EQ(a.est.size(), b.est.size());
  for (std::size_t k = 0; k < a.est.size(); ++k) {
    ASSERT_EQ(a.est[k].value, b.est[k].value) << "at " << static_cast<double>(k) * 0.005 << " s";
    ASSERT_EQ(a.est[k].std_dev, b.est[k].std_dev);
  }
}

}  // namespace

TEST(Fusion, TheDefaultPolicyIsFused) {
  std::vector<std::string> errors;
  const app::AppConfig cfg = app::load_app_config(app::default_car_file(), errors);
  ASSERT_TRUE(errors.empty());
  EXPECT_EQ(cfg.estimator.policy, app::OutputPolicy::kFused);
  EXPECT_EQ(app::EstimatorConfig{}.policy, app::OutputPolicy::kFused);
}

TEST(Fusion, FusedBeatsTheMkfAndSendsItsOwnStd) {
  app::GruModel model;
  load(model, bundled(), "fused_rnn1.vnn");
  const FusionRun& mkf = mkf_alone();
  const FusionRun gru = run(model, app::OutputPolicy::kGru);
  const FusionRun& fused = bundled_fused();
  const double vy_f = rmse(fused, "vy_m_s", 1);
  const double vy_g = rmse(gru, "vy_m_s", 1);
  const double vy_m = rmse(mkf, "vy_m_s", 1);
  std::printf("sample vy RMSE: fused %.3f, gru %.3f, mkf %.3f; vx: fused %.3f, gru %.3f, mkf %.3f\n", vy_f, vy_g, vy_m,
              rmse(fused, "vx_m_s", 0), rmse(gru, "vx_m_s", 0), rmse(mkf, "vx_m_s", 0));
  std::printf("network updates: applied %llu, gated %llu, not ready %llu\n",
              static_cast<unsigned long long>(fused.counters.fused_applied),
              static_cast<unsigned long long>(fused.counters.fused_gated),
              static_cast<unsigned long long>(fused.counters.fused_not_ready));
  // Issue 14's rule for every drive, for vx and vy: fused no more than 10 % worse than the better of network and
  // MKF. (On this 25 s drive the RNN-1s of the last three trainings had vy 0.053, 0.071 and 0.074 against the MKF's
  // 0.071, and the last one's vx, 0.085, is a little better than the fused 0.092; on the test and validation drives and
  // the held-out drives the network's vy is 2.7x and 1.9x better than the MKF's and fused vx equals the network's or
  // beats it, tools/eval/fusion_eval.sh.)
  EXPECT_LT(vy_f, 1.1 * std::min(vy_g, vy_m));
  EXPECT_LT(rmse(fused, "vx_m_s", 0), 1.1 * std::min(rmse(gru, "vx_m_s", 0), rmse(mkf, "vx_m_s", 0)));
  if (velest::platform::alloc_counter_linked()) {
    EXPECT_EQ(fused.allocations, 0U) << "the fused cyclic path allocated";
  }
  // After the warm-up the network's update enters nearly every step, and the
  // frames say FUSED and carry the fused filter's std (not "unknown").
  const std::size_t from = 400;
  std::size_t fused_cycles = 0;
  for (std::size_t k = from; k < fused.est.size(); ++k) {
    const app::Estimate& e = fused.est[k];
    if (e.network == app::NetworkUpdate::kApplied) {
      ++fused_cycles;
      ASSERT_EQ(e.source, drv::EstimatorSource::kFused);
      ASSERT_EQ(fused.std_frame_source[k], drv::EstimatorSource::kFused);
      ASSERT_TRUE(std::isfinite(e.std_dev[1]));
      ASSERT_NEAR(fused.std_frame_vy[k], e.std_dev[1], 0.006);  // 0.01 m/s resolution
      ASSERT_TRUE(std::isfinite(e.gru_std[1]) && e.gru_std[1] > 0.0);
    }
  }
  EXPECT_GT(static_cast<double>(fused_cycles), 0.9 * static_cast<double>(fused.est.size() - from));
  EXPECT_EQ(fused.counters.fused_applied, fused_cycles + count(fused, app::NetworkUpdate::kApplied, 0.0, 2.0));
  // --output gru now sends the network's own std too (with the speed's scale, as every source)
  const app::Estimate& last = gru.est.back();
  EXPECT_TRUE(std::isfinite(last.std_dev[1]));
  const double scale = last.speed_scale_std * last.value[1];
  EXPECT_DOUBLE_EQ(last.std_dev[1], std::sqrt(last.gru_std[1] * last.gru_std[1] + scale * scale));
}

// The filter takes the network's 200 updates a second as independent; their
// errors are correlated over seconds, so its posterior std alone collapses
// below the error. A state the network's value entered is sent with a std of
// at least the network's own (exactly the network's for fused_std_network's
// states), the valid bit judged on that std; the others keep the filter's.
TEST(Fusion, AFusedStateIsNoMoreCertainThanTheNetwork) {
  const FusionRun& fused = bundled_fused();
  const auto& truth = sample().truth;
  const auto& vx = truth.columns[*truth.column("vx_m_s")];
  std::size_t floored = 0;
  std::size_t into = 0;
  std::size_t within1 = 0;
  std::size_t within2 = 0;
  for (std::size_t k = 400; k < fused.est.size(); ++k) {
    const app::Estimate& e = fused.est[k];
    for (std::size_t i = 0; i < 2; ++i) {
      if (e.fused_into[i]) {
        ++into;
        ASSERT_GE(e.std_dev[i], e.gru_std[i]) << "state " << i << " at " << static_cast<double>(k) * 0.005 << " s";
        // the network's std, with the speed's scale (its own too) added as for any source
        const double scale = e.speed_scale_std * e.value[i];
        const bool at_network =
            std::fabs(e.std_dev[i] - std::sqrt(e.gru_std[i] * e.gru_std[i] + scale * scale)) <= 1e-12 * e.std_dev[i];
        floored += at_network ? 1U : 0U;
        // fused_std_network's states (vx by default) are sent with the network's std whatever the filter's
        ASSERT_TRUE(!app::EstimatorConfig{}.fused_std_network[i] || at_network)
            << "state " << i << " at " << static_cast<double>(k) * 0.005 << " s";
        ASSERT_TRUE(!e.valid[i] || e.std_dev[i] < 0.5) << "valid with a std above valid_std";
      }
    }
    const double err = std::fabs(e.value[0] - vx[k]);
    within1 += err <= e.std_dev[0] ? 1U : 0U;
    within2 += err <= 2.0 * e.std_dev[0] ? 1U : 0U;
  }
  const double n = static_cast<double>(fused.est.size() - 400);
  std::printf("fused vx within 1 std %.1f%%, 2 std %.1f%%; %zu of %zu fused states at the network's std\n",
              100.0 * static_cast<double>(within1) / n, 100.0 * static_cast<double>(within2) / n, floored, into);
  EXPECT_GT(static_cast<double>(into), 1.5 * n) << "the network's vx and vy enter nearly every step";
  // How often the floor binds depends on the network and the inflation (stop 25's RNN-1: 4664 of 9202, stop 26's:
  // 4195 of 9200; stop 29's with vx inflated 3.5, whose wider filter std is above the network's more often: 2380 of
  // 9201); a floor that did nothing would bind almost never.
  EXPECT_GT(floored, into / 8) << "the network's std is the binding one for a share of the fused states";
  EXPECT_GT(static_cast<double>(within2) / n, 0.8);
}

// The speed's own scale (the wheels' mean radius against the car file's) is in every vx and vy std sent,
// and only there: a common radius error declared in the car file widens the std by exactly that term and
// changes no estimate; a std so widened past its bound clears the valid bit.
TEST(Fusion, TheSentSpeedStdCarriesTheWheelRadiiScale) {
  const FusionRun& base = mkf_alone();
  const Drive& d = sample();
  std::vector<std::string> errors;
  app::AppConfig cfg = app::load_app_config(app::default_car_file(), errors);
  ASSERT_TRUE(errors.empty());
  cfg.estimator.policy = app::OutputPolicy::kMkf;
  cfg.mkf.wheel_radius.common_rel = 0.02;
  app::GruModel none;
  auto pipe = std::make_unique<app::Pipeline>(cfg, none, 0, 0);
  std::array<drv::CanFrame, app::kMaxCycleFrames> out{};
  std::size_t next = 0;
  std::size_t widened = 0;
  std::size_t cleared = 0;
  for (std::size_t k = 0; k < base.est.size(); ++k) {
    const TimeNs t = d.t0 + static_cast<TimeNs>(k) * est::kGridPeriodNs;
    while (next < d.frames.size() && d.frames[next].timestamp_ns <= t) {
      pipe->on_frame(d.frames[next].frame, d.frames[next].timestamp_ns);
      ++next;
    }
    pipe->cycle(t, out);
    const app::Estimate& e = pipe->estimator().estimate();
    const app::Estimate& b = base.est[k];
    ASSERT_EQ(e.value, b.value) << "at " << static_cast<double>(k) * 0.005 << " s";
    ASSERT_GE(e.speed_scale_std, 0.02);
    ASSERT_GT(b.speed_scale_std, 0.0) << "the car file's prior (wheel_radius_prior_rel)";
    for (std::size_t i = 0; i < 2; ++i) {
      const double own = e.std_dev[i] * e.std_dev[i] - std::pow(e.speed_scale_std * e.value[i], 2);
      const double own_base = b.std_dev[i] * b.std_dev[i] - std::pow(b.speed_scale_std * b.value[i], 2);
      ASSERT_NEAR(own, own_base, 1e-9 * (1.0 + own_base)) << "state " << i << " at " << static_cast<double>(k) * 0.005;
      widened += e.std_dev[i] > b.std_dev[i] ? 1U : 0U;
      ASSERT_TRUE(!e.valid[i] || e.std_dev[i] < cfg.mkf.validity.max_std[i]);
      cleared += b.valid[i] && !e.valid[i] ? 1U : 0U;
    }
    for (std::size_t i = 2; i < nn::kOutputCount; ++i) {
      ASSERT_EQ(e.std_dev[i], b.std_dev[i]) << "the yaw rate and accelerations have no speed scale";
    }
  }
  std::printf("common radius error 2 %%: %zu vx/vy stds widened, %zu valid bits cleared\n", widened, cleared);
  EXPECT_GT(widened, base.est.size()) << "vx and vy are widened wherever the car moves";
}

// The committed RNN-1 says it was trained on mirror images, so it runs averaged with its mirror image;
// `gru_mirror_average = false`, or a file without the flag, runs it once, the same bit for bit.
TEST(Fusion, ANetworkTrainedOnMirrorImagesIsAveragedWithItsMirrorImage) {
  const nn::ModelSpec flagged = bundled();
  ASSERT_TRUE(flagged.mirror_trained);
  nn::ModelSpec plain = flagged;
  plain.mirror_trained = false;
  app::GruModel with_flag;
  load(with_flag, flagged, "mirror_flagged.vnn");
  app::GruModel without_flag;
  load(without_flag, plain, "mirror_plain.vnn");
  const FusionRun averaged = run(with_flag, app::OutputPolicy::kGru);
  const FusionRun once =
      run(with_flag, app::OutputPolicy::kGru, [](app::EstimatorConfig& c) { c.gru_mirror_average = false; });
  expect_same_estimates(once, run(without_flag, app::OutputPolicy::kGru));
  std::size_t differ = 0;
  std::size_t wider = 0;
  for (std::size_t k = 0; k < averaged.est.size(); ++k) {
    differ += averaged.est[k].gru[1] != once.est[k].gru[1] ? 1U : 0U;
    wider += averaged.est[k].gru_std[1] > once.est[k].gru_std[1] ? 1U : 0U;
  }
  std::printf(
      "mirror average on the sample drive: network vx / vy RMSE %.4f / %.4f, once %.4f / %.4f; "
      "%zu of %zu steps differ, vy std wider at %zu\n",
      rmse(averaged, "vx_m_s", 0), rmse(averaged, "vy_m_s", 1), rmse(once, "vx_m_s", 0), rmse(once, "vy_m_s", 1),
      differ, averaged.est.size(), wider);
  EXPECT_GT(differ, averaged.est.size() * 9 / 10);
  EXPECT_LT(rmse(averaged, "vx_m_s", 0), 1.05 * rmse(once, "vx_m_s", 0));
  EXPECT_LT(rmse(averaged, "vy_m_s", 1), 1.05 * rmse(once, "vy_m_s", 1));
  EXPECT_EQ(averaged.allocations, 0U);
}

TEST(Fusion, ANetworkWithoutAVarianceHeadIsNotFused) {
  nn::ModelSpec v1 = bundled();
  v1.version = 1;
  v1.has_variance = false;
  app::GruModel model;
  load(model, v1, "fused_v1.vnn");
  const FusionRun& mkf = mkf_alone();
  const FusionRun fused = run(model, app::OutputPolicy::kFused);
  expect_same_estimates(fused, mkf);
  EXPECT_EQ(fused.counters.fused_applied, 0U);
  EXPECT_EQ(count(fused, app::NetworkUpdate::kNotReady), fused.est.size());
  EXPECT_EQ(fused.est.back().source, drv::EstimatorSource::kMkf);
}

TEST(Fusion, APredictedStdAboveItsBoundSkipsTheUpdate) {
  app::GruModel model;
  load(model, bundled(), "fused_std.vnn");
  const FusionRun& mkf = mkf_alone();
  // vy's bound below anything the network predicts: vx alone enters
  const FusionRun vx_only =
      run(model, app::OutputPolicy::kFused, [](app::EstimatorConfig& c) { c.gru_max_std[1] = 1e-4; });
  EXPECT_GT(vx_only.counters.fused_applied, 4000U);
  // every network step has vy above its bound; vx then enters, or (a step or two) the gate rejects it
  EXPECT_EQ(vx_only.counters.fused_state_high_variance, vx_only.counters.fused_applied + vx_only.counters.fused_gated);
  const FusionRun vx_fused = run(model, app::OutputPolicy::kFused, [](app::EstimatorConfig& c) {
    c.fused_outputs = {true, false, false, false, false};
  });
  expect_same_estimates(vx_only, vx_fused);
  // both bounds below it: nothing enters, the output is the MKF's, bit for bit
  const FusionRun fused = run(model, app::OutputPolicy::kFused, [](app::EstimatorConfig& c) {
    c.gru_max_std[0] = 1e-4;
    c.gru_max_std[1] = 1e-4;
  });
  expect_same_estimates(fused, mkf);
  EXPECT_EQ(fused.counters.fused_applied, 0U);
  EXPECT_GT(fused.counters.fused_high_variance, 4000U);
  EXPECT_EQ(fused.counters.fused_high_variance, count(fused, app::NetworkUpdate::kHighVariance));
  ASSERT_FALSE(fused.diag.empty());
  EXPECT_EQ(fused.diag.back().state, drv::NetworkState::kHighVariance);
  EXPECT_GT(fused.diag.back().high_variance, 4000U);
  EXPECT_EQ(fused.est.back().source, drv::EstimatorSource::kMkf);
  EXPECT_EQ(fused.std_frame_source.back(), drv::EstimatorSource::kMkf);
}

TEST(Fusion, AnInputOutsideItsTrainingRangeSkipsTheUpdate) {
  // The steering angle's recorded range narrowed to +-0.02 rad: the update is
  // skipped whenever the wheel is turned further, and applied otherwise.
  nn::ModelSpec spec = bundled();
  std::size_t steer = spec.inputs.size();
  for (std::size_t i = 0; i < spec.inputs.size(); ++i) {
    if (spec.inputs[i] == nn::Signal::steering_angle) {
      steer = i;
    }
  }
  ASSERT_LT(steer, spec.inputs.size());
  spec.input_min[steer] = -0.02F;
  spec.input_max[steer] = 0.02F;
  app::GruModel model;
  load(model, spec, "fused_range.vnn");
  const FusionRun fused =
      run(model, app::OutputPolicy::kFused, [](app::EstimatorConfig& c) { c.gru_input_range_margin = 0; });
  const auto& truth = sample().truth;
  const auto& delta = truth.columns[*truth.column("steer_rad")];
  std::size_t outside = 0;
  std::size_t applied = 0;
  for (std::size_t k = 400; k < fused.est.size(); ++k) {
    const app::Estimate& e = fused.est[k];
    if (e.network == app::NetworkUpdate::kOutOfRange) {
      ++outside;
      ASSERT_EQ(e.gru_outside, nn::Signal::steering_angle);
      ASSERT_NE(e.source, drv::EstimatorSource::kFused);
      ASSERT_GT(std::fabs(delta[k]), 0.015) << "at " << static_cast<double>(k) * 0.005 << " s";
    } else if (e.network == app::NetworkUpdate::kApplied) {
      ++applied;
      ASSERT_LT(std::fabs(delta[k]), 0.025);
    }
  }
  std::printf("outside the steering range: %zu steps skipped, %zu applied\n", outside, applied);
  EXPECT_GT(outside, 500U);
  EXPECT_GT(applied, 100U);
  EXPECT_EQ(fused.counters.fused_out_of_range, count(fused, app::NetworkUpdate::kOutOfRange));
  ASSERT_FALSE(fused.diag.empty());
  EXPECT_GT(fused.diag.back().out_of_range, 400U);  // VELEST_DIAG_NETWORK counts them
  // without the range check the same network is fused throughout
  const FusionRun unchecked =
      run(model, app::OutputPolicy::kFused, [](app::EstimatorConfig& c) { c.gru_input_range_margin = -1.0F; });
  EXPECT_EQ(unchecked.counters.fused_out_of_range, 0U);
}

// (One silent inverter without its substitute: [estimator] gru_substitute_missing_wheel = false.)
TEST(Fusion, AStaleInputSkipsTheUpdateUntilItIsFreshAgain) {
  app::GruModel model;
  load(model, bundled(), "fused_stale.vnn");
  const auto rl = drv::Inverter::kIds[2];
  const FusionRun fused = run(
      model, app::OutputPolicy::kFused, [](app::EstimatorConfig& c) { c.gru_substitute_missing_wheel = false; },
      [rl](const drv::CandumpRecord& r, double t) { return r.frame.arbitration_id() == rl && t > 10.0 && t < 12.0; });
  // 50 ms after the last frame the inverter's inputs are stale
  EXPECT_GE(count(fused, app::NetworkUpdate::kStaleInput, 10.2, 11.9), 335U);  // all 340 cycles
  EXPECT_EQ(count(fused, app::NetworkUpdate::kApplied, 10.2, 11.9), 0U);
  // Back at 12 s: as many fresh network steps as it was blind (at most its
  // warm-up, 1 s) still count as stale while its state forgets the held input.
  EXPECT_EQ(count(fused, app::NetworkUpdate::kApplied, 12.0, 12.95), 0U);
  EXPECT_GE(fused.counters.gru_recovering, 200U);  // (and any frame-loss blips elsewhere)
  EXPECT_GT(count(fused, app::NetworkUpdate::kApplied, 13.1, 17.0), static_cast<std::size_t>(0.9 * 3.9 / 0.005));
  EXPECT_EQ(fused.counters.fused_stale_input, count(fused, app::NetworkUpdate::kStaleInput));
  for (std::size_t k = static_cast<std::size_t>(10.2 / 0.005); k < static_cast<std::size_t>(11.9 / 0.005); ++k) {
    ASSERT_EQ(fused.est[k].source, drv::EstimatorSource::kMkf);
  }
}

// One inverter silent 10-12 s (issue 15): its wheel speed and torque come
// from its axle partner (network_inputs()), the network's inputs count as
// fresh and its vx and vy keep entering the filter; the substitute never fires
// on the fault-free drive. Two silent: no substitute, the network is skipped.
TEST(Fusion, OneSilentInverterKeepsTheNetworkInUseTwoDoNot) {
  app::GruModel model;
  load(model, bundled(), "fused_one_wheel.vnn");
  const FusionRun& clean = bundled_fused();
  EXPECT_EQ(clean.counters.gru_wheel_substituted, 0U);
  const auto silent = [](std::vector<std::uint32_t> ids) {
    return [ids](const drv::CandumpRecord& r, double t) {
      return std::find(ids.begin(), ids.end(), r.frame.arbitration_id()) != ids.end() && t > 10.0 && t < 12.0;
    };
  };
  const FusionRun one = run(model, app::OutputPolicy::kFused, {}, silent({drv::Inverter::kIds[2]}));
  // 50 ms after its last frame, 1.95 s of network steps at 200 Hz
  EXPECT_GE(one.counters.gru_wheel_substituted, 385U);
  EXPECT_LE(one.counters.gru_wheel_substituted, 395U);
  EXPECT_EQ(count(one, app::NetworkUpdate::kStaleInput, 10.0, 13.0), 0U);
  EXPECT_EQ(one.counters.gru_recovering, clean.counters.gru_recovering);
  EXPECT_GT(
      count(one, app::NetworkUpdate::kApplied, 10.1, 12.0),
      static_cast<std::size_t>(0.9 * static_cast<double>(count(clean, app::NetworkUpdate::kApplied, 10.1, 12.0))));
  std::size_t fused_source = 0;
  for (auto k = static_cast<std::size_t>(10.1 / 0.005); k < static_cast<std::size_t>(12.0 / 0.005); ++k) {
    fused_source += one.est[k].source == drv::EstimatorSource::kFused ? 1U : 0U;
  }
  EXPECT_GT(fused_source, 300U);
  EXPECT_EQ(one.allocations, 0U);
  // The network's own vx, vy over the outage against the fault-free run's.
  const auto& truth = sample().truth;
  const auto gru_rmse = [&truth](const FusionRun& r, std::size_t i) {
    const auto& col = truth.columns[*truth.column(i == 0 ? "vx_m_s" : "vy_m_s")];
    double sum = 0.0;
    std::size_t n = 0;
    for (auto k = static_cast<std::size_t>(10.1 / 0.005); k < static_cast<std::size_t>(12.0 / 0.005); ++k) {
      const double e = r.est[k].gru[i] - col[k];
      sum += e * e;
      ++n;
    }
    return std::sqrt(sum / static_cast<double>(n));
  };
  const FusionRun held = run(
      model, app::OutputPolicy::kFused, [](app::EstimatorConfig& c) { c.gru_substitute_missing_wheel = false; },
      silent({drv::Inverter::kIds[2]}));
  std::printf(
      "RL silent 10-12 s, network vx / vy RMSE there: %.3f / %.3f m/s with the substitute, %.3f / %.3f on the held "
      "inputs, %.3f / %.3f without the fault\n",
      gru_rmse(one, 0), gru_rmse(one, 1), gru_rmse(held, 0), gru_rmse(held, 1), gru_rmse(clean, 0), gru_rmse(clean, 1));
  EXPECT_LT(gru_rmse(one, 0), std::max(1.5 * gru_rmse(clean, 0), gru_rmse(clean, 0) + 0.1));
  EXPECT_LT(gru_rmse(one, 1), std::max(1.5 * gru_rmse(clean, 1), gru_rmse(clean, 1) + 0.1));

  // Meanwhile the network's std is gru_substituted_std_factor (2) times its variance head's; elsewhere as is.
  const FusionRun plain = run(
      model, app::OutputPolicy::kFused, [](app::EstimatorConfig& c) { c.gru_substituted_std_factor = 1.0; },
      silent({drv::Inverter::kIds[2]}));
  ASSERT_EQ(app::EstimatorConfig{}.gru_substituted_std_factor, 2.0);
  for (std::size_t k = 0; k < one.est.size(); ++k) {
    const double t = static_cast<double>(k) * 0.005;
    const double factor = t > 10.06 && t < 11.99 ? 2.0 : t < 10.04 || t > 12.01 ? 1.0 : 0.0;  // 0: the edges
    if (factor > 0.0 && std::isfinite(plain.est[k].gru_std[0])) {
      ASSERT_EQ(one.est[k].gru_std[0], factor * plain.est[k].gru_std[0]) << "at " << t << " s";
      ASSERT_EQ(one.est[k].gru_std[1], factor * plain.est[k].gru_std[1]) << "at " << t << " s";
    }
  }

  const FusionRun two =
      run(model, app::OutputPolicy::kFused, {}, silent({drv::Inverter::kIds[2], drv::Inverter::kIds[3]}));
  EXPECT_EQ(two.counters.gru_wheel_substituted, 0U);
  EXPECT_GE(count(two, app::NetworkUpdate::kStaleInput, 10.2, 11.9), 335U);
  EXPECT_EQ(count(two, app::NetworkUpdate::kApplied, 10.2, 11.9), 0U);
}

// An inverter dead from power-on (issue 15): never heard, it counts as silent
// once the other three have been heard for longer than gru_max_input_age_ns,
// so it gets the same substitute as one gone silent and the network keeps
// entering the filter for the whole drive. Without it (the substitute off,
// which for a wheel never heard is what the app did before) the estimate is
// the MKF's alone from start to end. Rear left and front right dead; then the
// rear left merely late (first frame at 3 s): substituted until then, its own
// readings from its first frame on, the network never stale.
TEST(Fusion, AnInverterDeadFromPowerOnKeepsTheNetworkInUse) {
  app::GruModel model;
  load(model, bundled(), "fused_dead_wheel.vnn");
  const FusionRun& clean = bundled_fused();
  const auto dead = [](std::uint32_t id, double until_s) {
    return
        [id, until_s](const drv::CandumpRecord& r, double t) { return r.frame.arbitration_id() == id && t < until_s; };
  };
  const std::size_t rows = clean.est.size();
  const auto gru_rmse = [](const FusionRun& r, std::size_t i, double from_s) {
    const auto& truth = sample().truth;
    const auto& col = truth.columns[*truth.column(i == 0 ? "vx_m_s" : "vy_m_s")];
    double sum = 0.0;
    std::size_t n = 0;
    for (auto k = static_cast<std::size_t>(from_s / 0.005); k < r.est.size(); ++k) {
      const double e = r.est[k].gru[i] - col[k];
      sum += e * e;
      ++n;
    }
    return std::sqrt(sum / static_cast<double>(n));
  };
  for (const std::size_t wheel : {std::size_t{2}, std::size_t{1}}) {
    const std::uint32_t id = drv::Inverter::kIds[wheel];
    const FusionRun one = run(model, app::OutputPolicy::kFused, {}, dead(id, 1e9));
    const FusionRun off = run(
        model, app::OutputPolicy::kFused, [](app::EstimatorConfig& c) { c.gru_substitute_missing_wheel = false; },
        dead(id, 1e9));
    std::printf(
        "%s dead from power-on: %llu network steps substituted of %zu; vx / vy RMSE fused %.3f / %.3f, network %.3f / "
        "%.3f; without the substitute (MKF alone) %.3f / %.3f; fault-free fused %.3f / %.3f, network %.3f / %.3f\n",
        wheel == 2 ? "RL" : "FR", static_cast<unsigned long long>(one.counters.gru_wheel_substituted), rows,
        rmse(one, "vx_m_s", 0), rmse(one, "vy_m_s", 1), gru_rmse(one, 0, 2.0), gru_rmse(one, 1, 2.0),
        rmse(off, "vx_m_s", 0), rmse(off, "vy_m_s", 1), rmse(clean, "vx_m_s", 0), rmse(clean, "vy_m_s", 1),
        gru_rmse(clean, 0, 2.0), gru_rmse(clean, 1, 2.0));
    if (wheel == 2) {  // the network never entered (one replay per wheel is enough: under the sanitizers, minutes)
      expect_same_estimates(off, run(model, app::OutputPolicy::kMkf, {}, dead(id, 1e9)));
    }
    EXPECT_EQ(off.counters.gru_wheel_substituted, 0U);
    EXPECT_GE(one.counters.gru_wheel_substituted, rows - 30);
    EXPECT_EQ(count(one, app::NetworkUpdate::kStaleInput, 0.1), 0U);
    EXPECT_EQ(one.allocations, 0U);
    EXPECT_GT(count(one, app::NetworkUpdate::kApplied, 2.0),
              static_cast<std::size_t>(0.9 * static_cast<double>(count(clean, app::NetworkUpdate::kApplied, 2.0))));
    // vx for both; vy for the front only: with a rear wheel's inputs from its partner the network's vy is off in the
    // sample drive's two long corners (12-17 s: RL's torque differs from RR's two to three times there, torque
    // vectoring the partner's torque cannot show), the same as for a rear inverter that goes silent after being
    // heard (RL silent from 5 s: network vy RMSE 0.164 m/s, fused 0.159; RL dead without the substitute, the MKF
    // alone: 0.128).
    for (const std::size_t i : {std::size_t{0}, std::size_t{1}}) {
      if (i == 1 && wheel >= 2) {
        continue;
      }
      const char* col = i == 0 ? "vx_m_s" : "vy_m_s";
      // (+0.025: FR dead from power-on, fused vy 0.060 against the fault-free 0.038 with the mirror average, 0.062
      // against 0.042 without it; the bound is 2x)
      EXPECT_LT(rmse(one, col, i), std::max(1.25 * rmse(clean, col, i), rmse(clean, col, i) + 0.025)) << col;
      if (i == 0) {
        EXPECT_LT(rmse(one, col, i), 0.5 * (rmse(clean, col, i) + rmse(off, col, i))) << col;
      }
      EXPECT_LT(gru_rmse(one, i, 2.0), std::max(1.5 * gru_rmse(clean, i, 2.0), gru_rmse(clean, i, 2.0) + 0.1)) << col;
    }
  }

  const FusionRun late = run(model, app::OutputPolicy::kFused, {}, dead(drv::Inverter::kIds[2], 3.0), 6.0);
  // The network's largest vx, vy difference from the fault-free run's: in the first 50 ms of RL's own readings,
  // and from then to 6 s.
  std::array<double, 5> worst{};  // 3-3.05 s, 3.05-4, 4-5, 5-6, and 3.05-6 s
  for (std::size_t k = 0; k < late.est.size(); ++k) {
    const double t = static_cast<double>(k) * 0.005;
    if (t > 3.0) {
      const double d = std::max(std::fabs(late.est[k].gru[0] - clean.est[k].gru[0]),
                                std::fabs(late.est[k].gru[1] - clean.est[k].gru[1]));
      const std::size_t bin = t < 3.05 ? 0 : t < 4.0 ? 1 : t < 5.0 ? 2 : 3;
      worst[bin] = std::max(worst[bin], d);
      if (bin > 0) {
        worst[4] = std::max(worst[4], d);
      }
    }
  }
  std::printf("RL first heard at 3 s: largest network difference 3.05-4 s %.4f, 4-5 s %.4f, 5-6 s %.4f\n", worst[1],
              worst[2], worst[3]);
  std::printf(
      "RL first heard at 3 s: %llu network steps substituted; network vx, vy at most %.3f m/s off the "
      "fault-free run's in the 50 ms after, %.4f from then to 6 s; fused vx / vy RMSE 2-6 s %.3f / %.3f\n",
      static_cast<unsigned long long>(late.counters.gru_wheel_substituted), worst[0], worst[4], rmse(late, "vx_m_s", 0),
      rmse(late, "vy_m_s", 1));
  // Its hidden state forgets the substituted seconds within one (the retrained RNN-1: 0.076 m/s in 3.05-4 s,
  // 0.0003 in 4-5 s; the RNN-1 before it 0.008 and 0.0002), and from then on it is the fault-free run's.
  EXPECT_LT(worst[0], 0.15);
  EXPECT_LT(worst[1], 0.15);
  EXPECT_LT(worst[2], 0.005);
  EXPECT_LT(worst[3], 0.005);
  EXPECT_GE(late.counters.gru_wheel_substituted, static_cast<std::uint64_t>(2.9 / 0.005) - 30);
  EXPECT_LE(late.counters.gru_wheel_substituted, static_cast<std::uint64_t>(2.95 / 0.005));
  EXPECT_EQ(count(late, app::NetworkUpdate::kStaleInput, 0.1), 0U);
  // Stale only in the first 50 ms (RL not yet silent: as many steps again recovering, in the warm-up).
  EXPECT_LE(late.counters.gru_recovering, clean.counters.gru_recovering + 10);
}

// All four inverters silent for 5 s, then back: the network stepped 5 s on
// held wheel speeds and torques, and its first outputs after their return are
// off. They must not enter the filter until its state has forgotten them; no
// valid vx or vy in the 2 s after the return is off by more than 3 of its std.
// (The sample drive is 25 s long: silent 10-15 s.)
TEST(Fusion, ANetworkBackFromStaleInputsIsNotFusedUntilItRecovers) {
  app::GruModel model;
  load(model, bundled(), "fused_recover.vnn");
  const FusionRun& clean = bundled_fused();
  const FusionRun fused = run(model, app::OutputPolicy::kFused, {}, [](const drv::CandumpRecord& r, double t) {
    const auto id = r.frame.arbitration_id();
    return std::find(drv::Inverter::kIds.begin(), drv::Inverter::kIds.end(), id) != drv::Inverter::kIds.end() &&
           t > 10.0 && t < 15.0;
  });
  const auto& truth = sample().truth;
  // The largest |error| / std of a valid state in [from, to) s.
  const auto worst = [&truth](const FusionRun& r, std::size_t i, double from, double to) {
    const auto& col = truth.columns[*truth.column(i == 0 ? "vx_m_s" : "vy_m_s")];
    double w = 0.0;
    for (auto k = static_cast<std::size_t>(from / 0.005); k < static_cast<std::size_t>(to / 0.005); ++k) {
      if (r.est[k].valid[i]) {
        w = std::max(w, std::fabs(r.est[k].value[i] - col[k]) / r.est[k].std_dev[i]);
      }
    }
    return w;
  };
  const double vx = worst(fused, 0, 15.0, 17.0);
  const double vy = worst(fused, 1, 15.0, 17.0);
  const double vy_clean = worst(clean, 1, 15.0, 17.0);
  std::printf(
      "2 s after the inverters' return, largest |error| / std of a valid state: vx %.2f, vy %.2f "
      "(without the fault: vy %.2f)\n",
      vx, vy, vy_clean);
  EXPECT_LE(vx, 3.0);
  EXPECT_LE(vy, std::max(3.0, 1.1 * vy_clean));  // the network's own vy error there is the fault-free one's
  EXPECT_EQ(count(fused, app::NetworkUpdate::kApplied, 15.0, 15.95), 0U);
  EXPECT_GT(count(fused, app::NetworkUpdate::kApplied, 16.1, 18.0), 300U);
}

TEST(Fusion, TheGateRejectsANetworkTheDynamicsContradict) {
  // A network whose vx is 4 m/s off (its dense bias shifted), with a confident
  // std: the wheels and IMUs contradict it, the chi-square gate rejects its vx
  // and the fused vx stays the MKF's, not the network's; its vy still enters.
  nn::ModelSpec spec = bundled();
  spec.dense_b[0] += 4.0F / spec.output_std[0];
  app::GruModel model;
  load(model, spec, "fused_biased.vnn");
  const FusionRun& mkf = mkf_alone();
  const FusionRun gru = run(model, app::OutputPolicy::kGru);
  const FusionRun fused = run(model, app::OutputPolicy::kFused);
  std::printf("biased network: vx RMSE gru %.3f, fused %.3f, mkf %.3f; gated %llu, applied %llu\n",
              rmse(gru, "vx_m_s", 0), rmse(fused, "vx_m_s", 0), rmse(mkf, "vx_m_s", 0),
              static_cast<unsigned long long>(fused.counters.fused_gated),
              static_cast<unsigned long long>(fused.counters.fused_applied));
  EXPECT_GT(rmse(gru, "vx_m_s", 0), 3.0);
  EXPECT_LT(rmse(fused, "vx_m_s", 0), 0.1 * rmse(gru, "vx_m_s", 0));
  // its vy still enters, and the fused vy is the unbiased network's fused vy, within 5 %
  EXPECT_LT(rmse(fused, "vy_m_s", 1), 1.05 * rmse(bundled_fused(), "vy_m_s", 1));
  std::size_t vy_into = 0;
  for (std::size_t k = 400; k < fused.est.size(); ++k) {
    vy_into += fused.est[k].fused_into[1] ? 1U : 0U;
  }
  EXPECT_GT(static_cast<double>(vy_into), 0.9 * static_cast<double>(fused.est.size() - 400));
  // every step after the warm-up has vx rejected
  const std::uint64_t after_warmup = fused.counters.fused_applied + fused.counters.fused_gated;
  EXPECT_GT(static_cast<double>(fused.counters.fused_state_gated), 0.98 * static_cast<double>(after_warmup));
  EXPECT_EQ(fused.counters.fused_reacquired, 0U);
  // with re-acquisition the filter tries the network's vx once a second
  // (off by default: a network this wrong can then pull the estimate off)
  const FusionRun reacquiring =
      run(model, app::OutputPolicy::kFused, [](app::EstimatorConfig& c) { c.fused_reacquire_after = 200; });
  EXPECT_GT(reacquiring.counters.fused_reacquired, 0U);
  EXPECT_GE(rmse(reacquiring, "vx_m_s", 0), 0.99 * rmse(fused, "vx_m_s", 0));
  // and with vy biased as well, whole updates are rejected
  spec.dense_b[1] += 6.0F / spec.output_std[1];
  app::GruModel both;
  load(both, spec, "fused_biased2.vnn");
  const FusionRun rejected = run(both, app::OutputPolicy::kFused);
  std::printf("vx and vy biased: gated %llu, applied %llu\n",
              static_cast<unsigned long long>(rejected.counters.fused_gated),
              static_cast<unsigned long long>(rejected.counters.fused_applied));
  EXPECT_GT(rejected.counters.fused_gated, 10 * rejected.counters.fused_applied);
  EXPECT_EQ(rejected.counters.fused_gated, count(rejected, app::NetworkUpdate::kGated));
  // the diagnostics frame counts the gated steps and says GATED
  ASSERT_FALSE(rejected.diag.empty());
  EXPECT_NEAR(static_cast<double>(rejected.diag.size()), static_cast<double>(sample().truth.rows()) / 20.0, 1.0);
  EXPECT_EQ(rejected.diag.back().state, drv::NetworkState::kGated);
  EXPECT_GT(rejected.diag.back().gated, 4000U);
  EXPECT_LE(rejected.diag.back().gated, rejected.counters.fused_state_gated);
  EXPECT_EQ(fused.diag.back().out_of_range, 0U);
}

namespace {

// The committed RNN-1 with `extra` appended to its inputs, their input weights
// zero: the same network, reading a velocity sensor it ignores.
nn::ModelSpec with_inputs(nn::ModelSpec spec, std::initializer_list<nn::Signal> extra) {
  auto& l = spec.layers[0];
  const std::size_t in = l.input_size;
  const std::size_t n = in + extra.size();
  std::vector<float> w(3 * l.hidden_size * n, 0.0F);
  for (std::size_t row = 0; row < 3 * l.hidden_size; ++row) {
    std::copy_n(l.w_ih.begin() + static_cast<std::ptrdiff_t>(row * in), in,
                w.begin() + static_cast<std::ptrdiff_t>(row * n));
  }
  l.w_ih = w;
  l.input_size = n;
  for (const nn::Signal s : extra) {
    spec.inputs.push_back(s);
    spec.input_mean.push_back(0.0F);
    spec.input_std.push_back(10.0F);
    spec.input_min.push_back(-130.0F);
    spec.input_max.push_back(130.0F);
  }
  return spec;
}

}  // namespace

// A network on a velocity sensor (issue 17): 15 inputs, the paper's 13 and
// GNSS vx, vy, run in the app's wider network; with the GNSS inputs' weights
// zero it is the committed RNN-1, cycle for cycle. GNSS silent for 2 s: its
// inputs are stale from gru_max_velocity_age_ms on and the update is skipped
// (MKF), the same drive with the 13-input network is not affected, and normal
// 20 Hz GNSS running is never stale.
TEST(Fusion, AStaleVelocitySensorInputSkipsTheUpdate) {
  const nn::ModelSpec spec = with_inputs(bundled(), {nn::Signal::gnss_vx, nn::Signal::gnss_vy});
  ASSERT_EQ(spec.inputs.size(), 15U);
  // The 13-input network refuses it with its architecture error, naming both.
  static nn::Rnn1 narrow;
  const auto e = narrow.load(spec, "gnss.vnn");
  ASSERT_TRUE(e);
  EXPECT_EQ(e->code, nn::LoadErrorCode::architecture);
  EXPECT_NE(e->message.find("the file holds GRU(15->64)"), std::string::npos) << e->message;
  EXPECT_NE(e->message.find("this network is GRU(<=13-><=64)"), std::string::npos) << e->message;
  app::GruModel model;
  load(model, spec, "fused_gnss.vnn");
  ASSERT_TRUE(std::holds_alternative<app::Rnn1AllSignals>(model));
  app::GruModel paper;
  load(paper, bundled(), "fused_rnn1_paper.vnn");
  ASSERT_TRUE(std::holds_alternative<nn::Rnn1>(paper));

  const FusionRun same = run(model, app::OutputPolicy::kFused);
  const FusionRun base = run(paper, app::OutputPolicy::kFused);
  // The wider network starts stepping at the first GNSS sample (a NaN input
  // before it), the other one earlier: their hidden states agree from a few
  // seconds on.
  double worst = 0.0;
  for (std::size_t k = static_cast<std::size_t>(5.0 / 0.005); k < same.est.size(); ++k) {
    for (std::size_t i = 0; i < 2; ++i) {
      if (std::isfinite(base.est[k].gru[i])) {
        worst = std::max(worst, std::fabs(same.est[k].gru[i] - base.est[k].gru[i]));
      }
    }
  }
  std::printf("15-input network with zero GNSS weights against RNN-1, from 5 s: max |vx, vy difference| %.2g m/s\n",
              worst);
  EXPECT_LT(worst, 1e-3);
  EXPECT_EQ(same.counters.fused_stale_input, base.counters.fused_stale_input);

  const auto gnss = drv::GnssVelocity::kId;
  const Drop silent = [gnss](const drv::CandumpRecord& r, double t) {
    return r.frame.arbitration_id() == gnss && t > 10.0 && t < 12.0;
  };
  const FusionRun fused = run(model, app::OutputPolicy::kFused, {}, silent);
  const FusionRun unaffected = run(paper, app::OutputPolicy::kFused, {}, silent);
  std::printf("GNSS silent 10-12 s: %zu cycles stale (13-input network: %zu); 2-10 s %zu\n",
              count(fused, app::NetworkUpdate::kStaleInput, 10.2, 11.9),
              count(unaffected, app::NetworkUpdate::kStaleInput, 10.2, 11.9),
              count(fused, app::NetworkUpdate::kStaleInput, 2.0, 10.0));
  EXPECT_GE(count(fused, app::NetworkUpdate::kStaleInput, 10.2, 11.9), 335U);  // all 340 cycles
  EXPECT_EQ(count(fused, app::NetworkUpdate::kApplied, 10.2, 11.9), 0U);
  for (std::size_t k = static_cast<std::size_t>(10.2 / 0.005); k < static_cast<std::size_t>(11.9 / 0.005); ++k) {
    ASSERT_EQ(fused.est[k].source, drv::EstimatorSource::kMkf);
  }
  EXPECT_EQ(count(unaffected, app::NetworkUpdate::kStaleInput, 10.2, 11.9), 0U);
  EXPECT_EQ(count(fused, app::NetworkUpdate::kStaleInput, 2.0, 10.0), 0U);
  // back at 12 s, after a warm-up (1 s) of recovery
  EXPECT_GT(count(fused, app::NetworkUpdate::kApplied, 13.1, 17.0), static_cast<std::size_t>(0.9 * 3.9 / 0.005));
}
