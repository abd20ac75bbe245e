// The whole per-cycle pipeline (decode, frontend, ZOH, MKF, GRU, selection,
// encoding) over the committed sample drive: accuracy against ground truth,
// zero allocations in the cyclic path, and the fault cases (IMU freeze, wheel
// dropout, silent inverters, frame loss, bad checksums, unrelated traffic).
#include "velest/app/pipeline.hpp"

#include <gtest/gtest.h>

#include <bit>

#include <cmath>
#include <cstdlib>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "grid_csv.hpp"
#include "sample_drive.hpp"
#include "test_paths.hpp"
#include "velest/app/can_layouts.hpp"
#include "velest/app/startup.hpp"
#include "velest/drivers/candump.hpp"
#include "velest/nn/kernel.hpp"
#include "velest/platform/alloc_counter.hpp"

namespace {

namespace app = velest::app;
namespace drv = velest::drivers;
namespace est = velest::estimation;
using est::TimeNs;

std::string src(const std::string& rel) { return velest::test::source_path(rel); }

using Drive = velest::test::SampleDrive;
const Drive& sample() { return velest::test::sample_drive(); }

// A frame filter: returns false to drop the frame; may modify it.
using Tamper = std::function<bool(drv::CandumpRecord&, double t_s)>;

struct ReplayRun {
  std::vector<app::Estimate> est;              // one per truth row
  std::vector<std::array<bool, 7>> sensor_ok;  // DiagStatus flags per diagnostics cycle
  std::vector<double> diag_t;
  std::uint64_t allocations{0};
  std::uint64_t decode_errors{0};
  std::uint64_t unknown{0};
  std::uint64_t offered{0};  // real frames offered to the tamper filter
};

app::AppConfig reference_config() {
  std::vector<std::string> errors;
  app::AppConfig c = app::load_app_config(app::default_car_file(), errors);
  EXPECT_TRUE(errors.empty()) << errors.front();
  return c;
}

ReplayRun replay(const Tamper& tamper, app::GruModel& model, app::OutputPolicy policy = app::OutputPolicy::kMkf,
                 int junk_per_frame = 0, bool substitute_frozen_imu = true) {
  const Drive& d = sample();
  app::AppConfig cfg = reference_config();
  cfg.estimator.policy = policy;
  cfg.estimator.gru_substitute_frozen_imu = substitute_frozen_imu;
  auto pipe = std::make_unique<app::Pipeline>(cfg, model, 0, 0);
  ReplayRun run;
  run.est.reserve(d.truth.rows());
  std::array<drv::CanFrame, app::kMaxCycleFrames> out{};
  std::size_t next = 0;
  velest::platform::AllocationCounter allocs;
  std::uint64_t excluded = 0;
  for (std::size_t k = 0; k < d.truth.rows(); ++k) {
    const TimeNs t = d.t0 + static_cast<TimeNs>(k) * est::kGridPeriodNs;
    while (next < d.frames.size() && d.frames[next].timestamp_ns <= t) {
      drv::CandumpRecord rec = d.frames[next++];
      ++run.offered;
      const bool keep = tamper ? tamper(rec, static_cast<double>(rec.timestamp_ns - d.t0) * 1e-9) : true;
      for (int j = 0; j < junk_per_frame; ++j) {
        drv::CanFrame junk{};
        junk.id = 0x500U + static_cast<std::uint32_t>(j);  // nobody's frame
        junk.len = 8;
        pipe->on_frame(junk, rec.timestamp_ns);
      }
      if (keep) {
        pipe->on_frame(rec.frame, rec.timestamp_ns);
      }
    }
    const std::size_t n = pipe->cycle(t, out);
    // Test bookkeeping (allocates) is kept out of the count.
    const std::uint64_t before = allocs.count();
    run.est.push_back(pipe->estimator().estimate());
    if (n == app::kMaxCycleFrames) {
      drv::Decoder dec;
      const auto r = dec.decode(out[4]);
      if (const auto* st = r.get<drv::DiagStatus>()) {
        run.sensor_ok.push_back({st->imu1_ok, st->imu2_ok, st->inverter_fl_ok, st->inverter_fr_ok, st->inverter_rl_ok,
                                 st->inverter_rr_ok, st->steering_ok});
        run.diag_t.push_back(static_cast<double>(k) * 0.005);
      }
    }
    excluded += allocs.count() - before;
  }
  run.allocations = allocs.count() - excluded;
  run.decode_errors = pipe->decoder().total_errors();
  run.unknown = pipe->decoder().unknown_id();
  return run;
}

double rmse(const ReplayRun& r, const char* truth_col, std::size_t out_index, double from_s = 1.0) {
  return velest::test::rmse_against_truth(r.est, truth_col, out_index, from_s);
}

// The baseline MKF's accuracy on the clean sample (paper: vx 0.78, vy 0.90 m/s).
constexpr double kVxBound = 0.4;
constexpr double kVyBound = 1.2;

void expect_accurate(const ReplayRun& r, double vx_bound = kVxBound, double vy_bound = kVyBound) {
  EXPECT_LT(rmse(r, "vx_m_s", 0), vx_bound);
  EXPECT_LT(rmse(r, "vy_m_s", 1), vy_bound);
  EXPECT_LT(rmse(r, "yaw_rate_rad_s", 2), 0.05);
  for (const auto& e : r.est) {
    for (const double v : e.value) {
      ASSERT_TRUE(std::isfinite(v));
    }
  }
}

}  // namespace

TEST(Pipeline, SampleDriveAccuracyAndNoAllocation) {
  app::GruModel none;
  const ReplayRun r = replay({}, none);
  ASSERT_EQ(r.est.size(), sample().truth.rows()) << "one estimate per 5 ms cycle";
  expect_accurate(r);
  EXPECT_EQ(r.decode_errors, 0u);
  if (velest::platform::alloc_counter_linked()) {
    EXPECT_EQ(r.allocations, 0u) << "the cyclic path allocated";
  }
  for (const auto& e : r.est) {
    ASSERT_EQ(e.source, drv::EstimatorSource::kMkf);
  }
}

TEST(Pipeline, GruFromTheBundledModelIsFarBetterThanNoEstimateAndCloseToTheMkf) {
  app::GruModel model;
  const auto err = app::load_gru(src("nn/models/rnn1.vnn"), 200.0F, model);
  ASSERT_FALSE(err) << *err;
  app::GruModel none;
  const ReplayRun mkf = replay({}, none);
  const ReplayRun gru = replay({}, model, app::OutputPolicy::kGru);
  if (velest::platform::alloc_counter_linked()) {
    EXPECT_EQ(gru.allocations, 0u) << "the cyclic path allocated";
  }
  // The network's accuracy is measured on the test and validation drives and on held-out drives
  // (tools/eval/fusion_eval.sh: its vy 2.7x and 1.9x better than the MKF's). On this one 25 s drive with an IMU freeze
  // it must be far better than no estimate (vy = 0: 0.360) and close to the MKF: the RNN-1s of the last three trainings
  // had vy 0.053, 0.071 and 0.074 against the MKF's 0.071 (the last one 0.085 against 0.076 before the freeze, 0.038
  // against 0.054 after).
  double vy_zero = 0.0;
  {
    const auto& t = sample().truth;
    const auto& vy = t.columns[*t.column("vy_m_s")];
    std::size_t n = 0;
    for (std::size_t k = static_cast<std::size_t>(1.0 / 0.005); k < gru.est.size(); ++k, ++n) {
      vy_zero += vy[k] * vy[k];
    }
    vy_zero = std::sqrt(vy_zero / static_cast<double>(n));
  }
  EXPECT_LT(rmse(gru, "vy_m_s", 1), 0.3 * vy_zero);
  EXPECT_LT(rmse(gru, "vy_m_s", 1), 1.1 * rmse(mkf, "vy_m_s", 1));
  EXPECT_LT(rmse(gru, "vx_m_s", 0), 1.0);
}

TEST(Pipeline, AFrozenImuFeedsTheNetworkTheOtherImusReadings) {
  // After IMU2 freezes (18 s; the MKF flags it about 20 ms later) the network
  // gets IMU1's readings in IMU2's inputs instead of a constant.
  app::GruModel model;
  const auto err = app::load_gru(src("nn/models/rnn1.vnn"), 200.0F, model);
  ASSERT_FALSE(err) << *err;
  const ReplayRun with = replay({}, model, app::OutputPolicy::kGru);
  const ReplayRun without = replay({}, model, app::OutputPolicy::kGru, 0, false);
  for (const auto& [col, out] : {std::pair{"vy_m_s", 1}, std::pair{"yaw_rate_rad_s", 2}, std::pair{"ay_m_s2", 4}}) {
    const double a = rmse(with, col, static_cast<std::size_t>(out), 19.0);
    const double b = rmse(without, col, static_cast<std::size_t>(out), 19.0);
    std::printf("after the freeze: %s RMSE %.3f with the substitution, %.3f without\n", col, a, b);
    EXPECT_LT(a, b) << col;
  }
  // Before the freeze both are the same network on the same inputs.
  std::size_t first_difference = with.est.size();
  for (std::size_t k = 0; k < with.est.size() && first_difference == with.est.size(); ++k) {
    if (with.est[k].value != without.est[k].value) {
      first_difference = k;
    }
  }
  std::printf("first difference at %.3f s\n", static_cast<double>(first_difference) * 0.005);
  EXPECT_GE(static_cast<double>(first_difference) * 0.005, 18.0);
}

TEST(Pipeline, EstimateCountersAreTheCyclesGridIndexSoASkippedCycleShows) {
  app::AppConfig cfg = reference_config();
  app::GruModel none;
  auto pipe = std::make_unique<app::Pipeline>(cfg, none, 0, 0);
  std::array<drv::CanFrame, app::kMaxCycleFrames> out{};
  drv::Decoder dec;
  std::vector<unsigned> counters;
  const TimeNs k0 = 359'433'364'647;             // a grid index (unix time / 5 ms)
  for (const TimeNs k : {k0, k0 + 1, k0 + 4}) {  // two periods skipped before the third cycle
    (void)pipe->cycle(k * est::kGridPeriodNs, out);
    for (std::size_t i = 0; i < app::kEstimateFrames; ++i) {
      const auto r = dec.decode(out[i]);
      counters.push_back(r.counter);
    }
  }
  const auto idx = [](TimeNs k) { return static_cast<unsigned>(k % 16); };
  EXPECT_EQ(counters, (std::vector<unsigned>{idx(k0), idx(k0), idx(k0), idx(k0 + 1), idx(k0 + 1), idx(k0 + 1),
                                             idx(k0 + 4), idx(k0 + 4), idx(k0 + 4)}));
}

TEST(Pipeline, FrozenImu2IsFlaggedAndTheEstimateHolds) {
  // The sample's IMU2 freezes at 18 s (the paper's outlier case).
  app::GruModel none;
  const ReplayRun r = replay({}, none);
  expect_accurate(r);
  bool frozen_seen = false;
  for (std::size_t i = 0; i < r.diag_t.size(); ++i) {
    if (r.diag_t[i] > 19.0) {
      EXPECT_FALSE(r.sensor_ok[i][1]) << "IMU2 at " << r.diag_t[i] << " s";
      frozen_seen = true;
    } else if (r.diag_t[i] > 2.0 && r.diag_t[i] < 17.0) {
      EXPECT_TRUE(r.sensor_ok[i][1]);
    }
  }
  EXPECT_TRUE(frozen_seen);
}

TEST(Pipeline, WheelDropoutAndSilentInvertersAreFlaggedAndRecover) {
  app::GruModel none;
  const auto inverter = [](const drv::CandumpRecord& r) {
    const auto id = r.frame.arbitration_id();
    return id >= drv::Inverter::kIds.front() && id <= drv::Inverter::kIds.back();
  };
  const ReplayRun fl =
      replay([&](drv::CandumpRecord& r,
                 double t) { return !(r.frame.arbitration_id() == drv::Inverter::kIds[0] && t > 8.0 && t < 10.0); },
             none);
  const ReplayRun all =
      replay([&](drv::CandumpRecord& r, double t) { return !(inverter(r) && t > 8.0 && t < 9.0); }, none);
  for (std::size_t i = 0; i < fl.diag_t.size(); ++i) {
    const double t = fl.diag_t[i];
    if (t > 8.3 && t < 9.9) {
      EXPECT_FALSE(fl.sensor_ok[i][2]) << "FL during its dropout at " << t;
      EXPECT_TRUE(fl.sensor_ok[i][3]) << "FR unaffected at " << t;
    }
    if (t > 10.5 && t < 17.0) {
      EXPECT_TRUE(fl.sensor_ok[i][2]) << "FL recovered at " << t;
    }
  }
  for (std::size_t i = 0; i < all.diag_t.size(); ++i) {
    const double t = all.diag_t[i];
    if (t > 8.3 && t < 8.9) {
      for (int w = 2; w < 6; ++w) {
        EXPECT_FALSE(all.sensor_ok[i][static_cast<std::size_t>(w)]) << "inverter " << w - 2 << " at " << t;
      }
    }
    if (t > 9.5 && t < 17.0) {
      for (int w = 2; w < 6; ++w) {
        EXPECT_TRUE(all.sensor_ok[i][static_cast<std::size_t>(w)]) << "inverter " << w - 2 << " recovered at " << t;
      }
    }
  }
  expect_accurate(fl);
  expect_accurate(all, 0.6, 1.3);
}

TEST(Pipeline, FrameLossBadChecksumsAndUnrelatedTrafficAreCountedNotFatal) {
  app::GruModel none;
  std::uint32_t lcg = 12345;
  const auto rnd = [&lcg] {
    lcg = lcg * 1664525U + 1013904223U;
    return static_cast<double>(lcg >> 8) / static_cast<double>(1U << 24);
  };
  std::uint64_t corrupted = 0;
  const ReplayRun r = replay(
      [&](drv::CandumpRecord& rec, double) {
        const double u = rnd();
        if (u < 0.03) {
          return false;  // lost
        }
        if (u < 0.06) {
          rec.frame.data[7] ^= 0x5A;  // bad checksum
          ++corrupted;
        }
        return true;
      },
      none);
  EXPECT_GE(r.decode_errors, corrupted);
  expect_accurate(r);

  // Ten unrelated frames (unknown IDs) before every real one.
  const ReplayRun flood = replay({}, none, app::OutputPolicy::kMkf, 10);
  EXPECT_EQ(flood.unknown, 10u * flood.offered);
  ASSERT_EQ(flood.est.size(), sample().truth.rows()) << "the flood must not cost a cycle";
  if (velest::platform::alloc_counter_linked()) {
    EXPECT_EQ(flood.allocations, 0u);
  }
  expect_accurate(flood);
}

namespace {
// Cycles from grid instant `from` (exclusive) to `to` (inclusive), fed the sample's frames stamped in (from, t].
std::vector<app::Estimate> cycles_between(app::Pipeline& pipe, TimeNs from, TimeNs to) {
  const Drive& d = sample();
  std::vector<app::Estimate> out;
  std::array<drv::CanFrame, app::kMaxCycleFrames> frames{};
  std::size_t next = 0;
  while (next < d.frames.size() && d.frames[next].timestamp_ns <= from) {
    ++next;
  }
  for (TimeNs t = from + est::kGridPeriodNs; t <= to; t += est::kGridPeriodNs) {
    while (next < d.frames.size() && d.frames[next].timestamp_ns <= t) {
      pipe.on_frame(d.frames[next].frame, d.frames[next].timestamp_ns);
      ++next;
    }
    (void)pipe.cycle(t, frames);
    out.push_back(pipe.estimator().estimate());
  }
  return out;
}
}  // namespace

// velest replay without --frames skips the encoding: the estimates must be those of the full cycle.
TEST(Pipeline, ACycleWithoutFramesEstimatesExactlyWhatTheFullCycleDoes) {
  app::GruModel model_full;  // one each: the network's hidden state is the model's
  app::GruModel model_bare;
  for (app::GruModel* m : {&model_full, &model_bare}) {
    const auto err = app::load_gru(src("nn/models/rnn1.vnn"), 200.0F, *m);
    ASSERT_FALSE(err) << *err;
  }
  const app::AppConfig config = reference_config();  // the fused default
  const auto full_pipe = std::make_unique<app::Pipeline>(config, model_full, 0, 0);
  const auto bare_pipe = std::make_unique<app::Pipeline>(config, model_bare, 0, 0);
  app::Pipeline& full = *full_pipe;
  app::Pipeline& bare = *bare_pipe;
  const Drive& d = sample();
  std::array<drv::CanFrame, app::kMaxCycleFrames> frames{};
  std::size_t next = 0;
  std::size_t compared = 0;
  const TimeNs t0 = d.frames.front().timestamp_ns;
  for (TimeNs t = t0; t <= d.frames.back().timestamp_ns; t += est::kGridPeriodNs) {
    while (next < d.frames.size() && d.frames[next].timestamp_ns <= t) {
      full.on_frame(d.frames[next].frame, d.frames[next].timestamp_ns);
      bare.on_frame(d.frames[next].frame, d.frames[next].timestamp_ns);
      ++next;
    }
    ASSERT_GE(full.cycle(t, frames), 3U);
    bare.cycle_without_frames(t);
    const app::Estimate& a = full.estimator().estimate();
    const app::Estimate& b = bare.estimator().estimate();
    ASSERT_EQ(a.t_ns, b.t_ns);
    ASSERT_EQ(a.source, b.source);
    ASSERT_EQ(a.valid, b.valid);
    for (std::size_t i = 0; i < a.value.size(); ++i) {
      ASSERT_EQ(std::bit_cast<std::uint64_t>(a.value[i]), std::bit_cast<std::uint64_t>(b.value[i])) << "t " << t;
      ASSERT_EQ(std::bit_cast<std::uint64_t>(a.std_dev[i]), std::bit_cast<std::uint64_t>(b.std_dev[i])) << "t " << t;
    }
    ++compared;
  }
  EXPECT_GT(compared, 1000U);
  EXPECT_EQ(full.cycles(), bare.cycles());
}

namespace {
void expect_reset_is_a_new_pipeline(app::OutputPolicy policy, app::GruModel& model);
}  // namespace

// After a gap (velest replay, velest run) the pipeline starts over: after
// reset() it estimates exactly what a new pipeline does from the same frames,
// network included (hidden state, warm-up), bit for bit.
TEST(Pipeline, ResetStartsOverExactlyAsANewPipeline) {
  app::GruModel model;
  const auto err = app::load_gru(src("nn/models/rnn1.vnn"), 200.0F, model);
  ASSERT_FALSE(err) << *err;
  for (const auto policy : {app::OutputPolicy::kGruWithFallback, app::OutputPolicy::kFused}) {
    SCOPED_TRACE(static_cast<int>(policy));
    expect_reset_is_a_new_pipeline(policy, model);
  }
}

namespace {
void expect_reset_is_a_new_pipeline(app::OutputPolicy policy, app::GruModel& model) {
  app::AppConfig cfg = reference_config();
  cfg.estimator.policy = policy;
  const TimeNs t0 = sample().t0;
  const TimeNs cut = t0 + 10'000'000'000;
  const TimeNs end = t0 + 20'000'000'000;

  auto used = std::make_unique<app::Pipeline>(cfg, model, 0, 0);
  (void)cycles_between(*used, t0 - est::kGridPeriodNs, cut);
  velest::platform::AllocationCounter allocs;
  used->reset();
  const std::uint64_t reset_allocs = allocs.count();
  const auto after_reset = cycles_between(*used, cut, end);
  EXPECT_EQ(used->estimator().counters().resets, 1U);
  if (velest::platform::alloc_counter_linked()) {
    EXPECT_EQ(reset_allocs, 0U) << "reset() allocated";
  }
  used.reset();

  auto fresh = std::make_unique<app::Pipeline>(cfg, model, 0, 0);
  const auto from_new = cycles_between(*fresh, cut, end);
  ASSERT_EQ(after_reset.size(), from_new.size());
  std::size_t gru_sent = 0;
  for (std::size_t k = 0; k < from_new.size(); ++k) {
    const auto& a = after_reset[k];
    const auto& b = from_new[k];
    ASSERT_EQ(a.source, b.source) << "cycle " << k;
    ASSERT_EQ(a.valid, b.valid) << "cycle " << k;
    for (std::size_t i = 0; i < a.value.size(); ++i) {
      ASSERT_EQ(a.value[i], b.value[i]) << "cycle " << k << " output " << i;
      ASSERT_EQ(a.mkf[i], b.mkf[i]) << "cycle " << k << " output " << i;
    }
    gru_sent += a.source == drv::EstimatorSource::kGru ? 1U : 0U;
  }
  if (policy == app::OutputPolicy::kGruWithFallback) {
    EXPECT_GT(gru_sent, 0U) << "the network never took over after its warm-up";
    EXPECT_NE(from_new.front().source, drv::EstimatorSource::kGru) << "a reset network must warm up again";
  }
}
}  // namespace

// VELEST_DIAG_NETWORK_RUN names the kernel exactly (VELEST_DIAG_IDENT's 2-bit family has no AVX-512), the
// precision, and counts the network steps with substituted inputs as the estimator does: the sample drive
// with the rear-left inverter silent from 10 to 12 s (wheel substitute) and its IMU2 freeze at 18 s.
TEST(Pipeline, TheNetworkRunFrameNamesTheKernelPrecisionAndSubstitutions) {
  app::GruModel model;
  const auto err = app::load_gru(src("nn/models/rnn1.vnn"), 200.0F, model);
  ASSERT_FALSE(err) << *err;
  const app::AppConfig config = reference_config();  // the fused default, substitutes on
  const auto pipe = std::make_unique<app::Pipeline>(config, model, 0, 0);
  const Drive& d = sample();
  std::array<drv::CanFrame, app::kMaxCycleFrames> out{};
  drv::Decoder dec;
  std::size_t next = 0;
  std::size_t runs = 0;
  drv::DiagNetworkRun last{};
  drv::DiagIdent ident{};
  for (std::size_t k = 0; k < d.truth.rows(); ++k) {
    const TimeNs t = d.t0 + static_cast<TimeNs>(k) * est::kGridPeriodNs;
    while (next < d.frames.size() && d.frames[next].timestamp_ns <= t) {
      const drv::CandumpRecord& rec = d.frames[next++];
      const double ts = static_cast<double>(rec.timestamp_ns - d.t0) * 1e-9;
      if (rec.frame.id == 0x112U && ts >= 10.0 && ts < 12.0) {  // INVERTER_RL
        continue;
      }
      pipe->on_frame(rec.frame, rec.timestamp_ns);
    }
    const std::size_t n = pipe->cycle(t, out);
    for (std::size_t i = app::kEstimateFrames; i < n; ++i) {
      const drv::DecodeResult r = dec.decode(out[i]);
      ASSERT_TRUE(r.ok()) << "frame " << i << " at " << k;
      if (const auto* m = r.get<drv::DiagNetworkRun>()) {
        // Every frame is a total since start, equal to the estimator's counter at this cycle.
        const app::EstimatorCounters& c = pipe->estimator().counters();
        ASSERT_EQ(m->wheel_substituted, std::min<std::uint64_t>(c.gru_wheel_substituted, 65535U));
        ASSERT_EQ(m->imu_substituted, std::min<std::uint64_t>(c.gru_imu_substituted, 65535U));
        last = *m;
        ++runs;
      } else if (const auto* id = r.get<drv::DiagIdent>()) {
        ident = *id;
      }
    }
  }
  ASSERT_GT(runs, 100U);
  const velest::nn::Kernel k = velest::nn::selected_kernel();
  EXPECT_EQ(static_cast<int>(last.nn_kernel), static_cast<int>(k));
  EXPECT_EQ(static_cast<int>(ident.nn_kernel),
            k == velest::nn::Kernel::avx512 ? static_cast<int>(drv::NnKernelFamily::kAvx2) : static_cast<int>(k));
  EXPECT_EQ(last.nn_precision, drv::NnPrecision::kFloat);
  // 2 s of the silent inverter at 200 Hz, less the staleness timeout before the wheel counts as silent.
  EXPECT_GT(last.wheel_substituted, 300U);
  EXPECT_LT(last.wheel_substituted, 400U);
  EXPECT_GT(last.imu_substituted, 0U);
}

// A layout without VELEST_DIAG_NETWORK_RUN (velest-can-1.0's DBC) sends the other frames, not an empty one.
TEST(Pipeline, AFrameTheOutputLayoutLacksIsNotSent) {
  app::AppConfig config = reference_config();
  config.can.dbc = src("drivers/legacy/velest-can-1.0.dbc");
  app::CanLayouts layouts;
  const std::vector<std::string> errors = app::load_can_layouts(config.can, "car.toml", layouts);
  ASSERT_TRUE(errors.empty()) << errors.front();
  app::GruModel none;
  const auto pipe = std::make_unique<app::Pipeline>(config, none, 0, 0, layouts);
  std::array<drv::CanFrame, app::kMaxCycleFrames> out{};
  const std::size_t n = pipe->cycle(0, out);  // grid index 0: a diagnostics instant
  EXPECT_EQ(n, app::kMaxCycleFrames - 1);
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_NE(out[i].id, 0U) << i;
    EXPECT_EQ(out[i].len, 8U) << i;
  }
}
