// The car's own CAN database at run time ([can].dbc and [can].mapping): the
// layouts velest builds from it, every refusal (each naming the key, the file
// and the line), and the sample drive transcoded into a team's layout (other
// identifiers, Motorola byte order, g, deg/s, deg and km/h, 29-bit inverter
// frames, no CRCs) estimating what the same drive in velest.dbc estimates.
#include "velest/app/can_layouts.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "test_paths.hpp"
#include "velest/app/outputs.hpp"
#include "velest/app/pipeline.hpp"
#include "velest/app/startup.hpp"
#include "velest/drivers/candump.hpp"
#include "velest/drivers/codec.hpp"

namespace {

namespace app = velest::app;
namespace drv = velest::drivers;
namespace est = velest::estimation;

std::string src(const std::string& rel) { return velest::test::source_path(rel); }

std::string slurp(const std::string& path) {
  std::ifstream in{path};
  return {std::istreambuf_iterator<char>{in}, std::istreambuf_iterator<char>{}};
}

std::string write_temp(const std::string& name, const std::string& text) {
  const std::string path = testing::TempDir() + name;
  std::ofstream{path} << text;
  return path;
}

app::CanConfig team(const std::string& dbc = src("test/data/can/team.dbc"),
                    const std::string& map = src("test/data/can/team.map")) {
  app::CanConfig c;
  c.dbc = dbc;
  c.mapping = map;
  return c;
}

std::string joined(const std::vector<std::string>& errors) {
  std::string s;
  for (const auto& e : errors) {
    s += e + "\n";
  }
  return s;
}

TEST(CanLayouts, WithoutADbcBothAreVelestDbc) {
  app::CanLayouts l;
  ASSERT_TRUE(app::load_can_layouts(app::CanConfig{}, "car.toml", l).empty());
  EXPECT_EQ(l.input.message_count, drv::default_layout().message_count);
  EXPECT_EQ(l.output.index_of(drv::MessageKind::kEstimateVelocity, 0),
            drv::default_layout().index_of(drv::MessageKind::kEstimateVelocity, 0));
}

TEST(CanLayouts, AMappingNeedsADbc) {
  app::CanConfig c;
  c.mapping = "team.map";
  app::CanLayouts l;
  const auto e = app::load_can_layouts(c, "car.toml", l);
  ASSERT_EQ(e.size(), 1U);
  EXPECT_EQ(e[0], "car.toml: [can].mapping: a signal mapping needs [can].dbc");
}

TEST(CanLayouts, TheTeamDatabaseIsDecodedAndVelestsOwnFramesAreSent) {
  app::CanLayouts l;
  const auto e = app::load_can_layouts(team(), "car.toml", l);
  ASSERT_TRUE(e.empty()) << joined(e);
  EXPECT_EQ(l.input.message_count, 8);
  const int imu = l.input.index_of(drv::MessageKind::kImu1, 0);
  ASSERT_GE(imu, 0);
  EXPECT_EQ(l.input.messages[static_cast<std::size_t>(imu)].id, 1280U);
  const int rr = l.input.index_of(drv::MessageKind::kInverter, 3);
  ASSERT_GE(rr, 0);
  EXPECT_EQ(l.input.messages[static_cast<std::size_t>(rr)].id, 2566844163U);  // 29-bit, EFF flag set
  const int out = l.output.index_of(drv::MessageKind::kEstimateVelocity, 0);
  ASSERT_GE(out, 0);
  EXPECT_EQ(l.output.messages[static_cast<std::size_t>(out)].id, 0x400U);
  EXPECT_NE(l.source.find("team.dbc + "), std::string::npos) << l.source;
  EXPECT_NE(l.source.find("outputs from velest.dbc"), std::string::npos) << l.source;
}

TEST(CanLayouts, ADatabaseThatMapsVelestsFramesSendsThemFromIt) {
  app::CanLayouts l;
  const auto e = app::load_can_layouts(team(src("drivers/velest.dbc"), ""), "car.toml", l);
  ASSERT_TRUE(e.empty()) << joined(e);
  EXPECT_NE(l.source.find("outputs from " + src("drivers/velest.dbc")), std::string::npos) << l.source;
  // velest.dbc loaded at run time gives the frames it was generated into.
  app::OutputEncoder from_file{l.output};
  app::OutputEncoder built_in;
  app::Estimate est{};
  est.value = {12.5, -0.75, 0.3, 1.0, -2.0};
  est.valid.fill(true);
  std::array<drv::CanFrame, app::kEstimateFrames> a{};
  std::array<drv::CanFrame, app::kEstimateFrames> b{};
  from_file.estimate(est, a);
  built_in.estimate(est, b);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].id, b[i].id);
    EXPECT_EQ(a[i].len, b[i].len);
    EXPECT_EQ(a[i].data, b[i].data) << "frame " << i;
  }
}

TEST(CanLayouts, ErrorsNameTheKeyTheFileAndTheLine) {
  app::CanLayouts l;
  auto e = app::load_can_layouts(team("/nonexistent/team.dbc"), "car.toml", l);
  ASSERT_EQ(e.size(), 1U);
  EXPECT_EQ(e[0].rfind("car.toml: [can].dbc: /nonexistent/team.dbc", 0), 0U) << e[0];

  std::string map = slurp(src("test/data/can/team.map"));
  map += "Imu2.ax_mps2 = NO_SUCH_FRAME.acc * 9.80665\n";
  const std::size_t bad_line = static_cast<std::size_t>(std::count(map.begin(), map.end(), '\n'));
  const std::string map_path = write_temp("bad.map", map);
  e = app::load_can_layouts(team(src("test/data/can/team.dbc"), map_path), "car.toml", l);
  ASSERT_EQ(e.size(), 1U);
  const std::string where = "car.toml: [can].mapping: " + map_path + ":" + std::to_string(bad_line) + ": ";
  EXPECT_EQ(e[0].rfind(where, 0), 0U) << e[0];
  EXPECT_NE(e[0].find("NO_SUCH_FRAME"), std::string::npos) << e[0];
}

TEST(CanLayouts, AnInputOnAnOutputIdentifierIsRefused) {
  std::string dbc = slurp(src("test/data/can/team.dbc"));
  const std::string from = "BO_ 300 EPS_STATUS";
  dbc.replace(dbc.find(from), from.size(), "BO_ 1024 EPS_STATUS");
  dbc.replace(dbc.find("BO_ 300 5;"), 10, "BO_ 1024 5;");
  app::CanLayouts l;
  const auto e = app::load_can_layouts(team(write_temp("clash.dbc", dbc)), "car.toml", l);
  ASSERT_EQ(e.size(), 1U) << joined(e);
  EXPECT_NE(e[0].find("input frame EPS_STATUS (0x400) has the identifier of velest's output frame"), std::string::npos)
      << e[0];
}

TEST(CanLayouts, SomeButNotAllOutputFramesIsRefused) {
  std::string dbc = slurp(src("test/data/can/team.dbc"));
  dbc.insert(dbc.find("CM_ BO_ 1280"),
             "BO_ 1792 VELEST_VEL: 8 ECU\n SG_ vx : 0|16@1- (0.002,0) [-60|60] \"m/s\" DATALOGGER\n\n");
  const std::string map = slurp(src("test/data/can/team.map")) + "EstimateVelocity.vx_mps = VELEST_VEL.vx\n";
  app::CanLayouts l;
  const auto e =
      app::load_can_layouts(team(write_temp("partial.dbc", dbc), write_temp("partial.map", map)), "car.toml", l);
  ASSERT_EQ(e.size(), 1U) << joined(e);
  EXPECT_NE(e[0].find("maps some of velest's output frames but not all (missing: EstimateAcceleration"),
            std::string::npos)
      << e[0];
}

TEST(CanLayouts, ANetworkNeedingASignalTheMappingLeavesOutIsRefused) {
  // The team's mapping without the inverters' torques; the bundled RNN-1 uses the rear torques.
  std::string map;
  std::istringstream in{slurp(src("test/data/can/team.map"))};
  for (std::string line; std::getline(in, line);) {
    if (line.find("motor_torque_nm") == std::string::npos) {
      map += line + "\n";
    }
  }
  std::string cfg = slurp(app::default_car_file());
  const std::string can = "[can]\n";
  cfg.replace(
      cfg.find(can), can.size(),
      can + "dbc = \"" + src("test/data/can/team.dbc") + "\"\nmapping = \"" + write_temp("notorque.map", map) + "\"\n");
  cfg.replace(cfg.find("dbc = \"\"\n"), 9, "");
  cfg.replace(cfg.find("mapping = \"\"\n"), 13, "");
  const std::string weights = "weights = \"../../nn/models/rnn1.vnn\"";
  cfg.replace(cfg.find(weights), weights.size(), "weights = \"" + src("nn/models/rnn1.vnn") + "\"");
  app::StartupOptions o;
  o.config_path = write_temp("notorque.toml", cfg);
  app::Startup s;
  static app::GruModel model;
  const auto errors = app::start_up(o, s, model);
  ASSERT_TRUE(errors.empty()) << joined(errors);  // the MKF still runs
  EXPECT_TRUE(std::holds_alternative<std::monostate>(model));
  EXPECT_NE(s.gru_status.find("network refused"), std::string::npos) << s.gru_status;
  EXPECT_NE(s.gru_status.find("torque_rl"), std::string::npos) << s.gru_status;

  o.policy = app::OutputPolicy::kGru;  // a network is required: velest does not start
  EXPECT_FALSE(app::start_up(o, s, model).empty());
}

// The sample drive, decoded with velest.dbc and re-encoded in the team's
// layout. Every re-encoded frame must decode, through the team's DBC and
// mapping, to the velest.dbc values within half a quantum of the team's signal.
std::vector<drv::CandumpRecord> transcode(const std::vector<drv::CandumpRecord>& in, const drv::CanLayout& to) {
  drv::Decoder dec;
  drv::Decoder back{to};
  drv::Encoder enc{to};
  std::vector<drv::CandumpRecord> out;
  std::size_t checked = 0;
  for (const auto& r : in) {
    const auto d = dec.decode(r.frame);
    if (!d.ok()) {
      continue;
    }
    drv::CandumpRecord t = r;
    t.frame = enc.encode(d.message);
    if (t.frame.len == 0) {
      continue;  // not in the team's database
    }
    out.push_back(t);
    const auto b = back.decode(t.frame);
    EXPECT_TRUE(b.ok()) << "frame " << out.size();
    drv::SignalValues want{};
    drv::SignalValues got{};
    drv::MessageKind kind{};
    std::uint8_t instance{};
    drv::values_of(d.message, want, kind, instance);
    drv::values_of(b.message, got, kind, instance);
    const auto& layout = to.messages[static_cast<std::size_t>(b.message_index)];
    for (std::size_t i = 0; i < drv::signal_count(kind); ++i) {
      if (layout.signals[i].present) {
        EXPECT_LE(std::abs(got[i] - want[i]), 0.5 * std::abs(layout.signals[i].factor) * (1 + 1e-9) + 1e-12)
            << drv::kind_name(kind) << "." << drv::signal_names(kind)[i];
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, in.size());
  return out;
}

// `steps` cycles of 5 ms from the first grid instant after `t_first`.
std::vector<app::Estimate> replay(const std::vector<drv::CandumpRecord>& frames, const app::CanLayouts& layouts,
                                  est::TimeNs t_first, std::size_t steps, std::uint64_t& decode_errors) {
  std::vector<std::string> errors;
  const app::AppConfig cfg = app::load_app_config(app::default_car_file(), errors);
  app::GruModel none;
  auto pipe = std::make_unique<app::Pipeline>(cfg, none, 0, 0, layouts);
  std::vector<app::Estimate> est;
  std::array<drv::CanFrame, app::kMaxCycleFrames> out{};
  std::size_t next = 0;
  const est::TimeNs t0 = (t_first / est::kGridPeriodNs + 1) * est::kGridPeriodNs;
  for (std::size_t k = 0; k < steps; ++k) {
    const est::TimeNs t = t0 + static_cast<est::TimeNs>(k) * est::kGridPeriodNs;
    while (next < frames.size() && frames[next].timestamp_ns <= t) {
      pipe->on_frame(frames[next].frame, frames[next].timestamp_ns);
      ++next;
    }
    (void)pipe->cycle(t, out);
    est.push_back(pipe->estimator().estimate());
  }
  decode_errors = pipe->decoder().total_errors();
  return est;
}

TEST(CanLayouts, TheSampleDriveInTheTeamsLayoutEstimatesTheSame) {
  std::vector<drv::CandumpRecord> frames;
  drv::CandumpReader r;
  ASSERT_TRUE(r.open(src("test/data/sim/sample.log").c_str()));
  drv::CandumpRecord rec{};
  while (r.next(rec)) {
    frames.push_back(rec);
  }
  app::CanLayouts team_layouts;
  ASSERT_TRUE(app::load_can_layouts(team(), "car.toml", team_layouts).empty());
  const auto team_frames = transcode(frames, team_layouts.input);
  ASSERT_GT(team_frames.size(), frames.size() * 9 / 10);  // GNSS is not in the team's database
  EXPECT_NE(team_frames.front().frame.id, frames.front().frame.id);

  std::uint64_t errors_builtin = 0;
  std::uint64_t errors_team = 0;
  const est::TimeNs t_first = frames.front().timestamp_ns;
  const auto steps = static_cast<std::size_t>((frames.back().timestamp_ns - t_first) / est::kGridPeriodNs);
  const auto a = replay(frames, app::builtin_can_layouts(), t_first, steps, errors_builtin);
  const auto b = replay(team_frames, team_layouts, t_first, steps, errors_team);
  EXPECT_EQ(errors_team, 0U);
  ASSERT_EQ(a.size(), b.size());
  // The team's scalings differ (e.g. 0.0002 g against 0.002 m/s^2), so the
  // decoded values differ by up to half a quantum. The estimates agree except
  // for a transient at the launch (2.5-3.5 s, up to 0.18 m/s in vx, measured):
  // the wheel update's discrete choices (which wheel, gating) flip on those
  // differences, and the filter converges back.
  for (const std::size_t o : {0U, 1U}) {
    double sum = 0.0;
    double worst = 0.0;
    for (std::size_t k = 200; k < a.size(); ++k) {
      const double d = a[k].value[o] - b[k].value[o];
      sum += d * d;
      worst = std::max(worst, std::abs(d));
    }
    const double rms = std::sqrt(sum / static_cast<double>(a.size() - 200));
    EXPECT_LT(rms, 0.03) << "output " << o;
    EXPECT_LT(worst, 0.25) << "output " << o;
    std::printf("output %zu: rms difference %.2e m/s, worst %.2e m/s\n", o, rms, worst);
  }
}

// A log in another layout decodes without an error into wrong values; its inverter frames give it
// away. velest-can-1.0 read as 2.0: the torque's low bits in the speed's top bits.
TEST(LogLayoutCheck, AVelestCan10LogReadAsTodaysLayoutIsAMismatch) {
  const std::string old_log = src("test/data/can/velest-can-1.0.head.log");
  const app::LogLayoutCheck c = app::check_log_layout(old_log, app::builtin_can_layouts().input);
  std::printf("velest-can-1.0 log read as 2.0: %zu of %zu pairs jump\n", c.jumps, c.pairs);
  EXPECT_GT(c.pairs, 500U);
  EXPECT_GT(c.jumps * 2, c.pairs);
  EXPECT_TRUE(c.mismatch());
  const std::string e = app::log_layout_error(old_log, c, app::builtin_can_layouts());
  EXPECT_EQ(e.rfind(old_log + ": " + std::to_string(c.jumps) + " of the first " + std::to_string(c.pairs), 0), 0U) << e;
  EXPECT_NE(e.find("velest's own is " + std::string{drv::kDbcVersion}), std::string::npos) << e;
  EXPECT_NE(e.find("drivers/legacy/velest-can-1.0.dbc"), std::string::npos) << e;
  EXPECT_EQ(e.find('\n'), std::string::npos) << "one line";

  // read with its own DBC, the same log is a plausible drive
  app::CanLayouts legacy;
  app::CanConfig can;
  can.dbc = src("drivers/legacy/velest-can-1.0.dbc");
  ASSERT_TRUE(app::load_can_layouts(can, "car.toml", legacy).empty());
  const app::LogLayoutCheck l = app::check_log_layout(old_log, legacy.input);
  EXPECT_GT(l.pairs, 1000U);
  EXPECT_EQ(l.jumps, 0U);
  EXPECT_FALSE(l.mismatch());
}

TEST(LogLayoutCheck, TodaysDrivesAndLogsWithoutInvertersPass) {
  const app::LogLayoutCheck c =
      app::check_log_layout(src("test/data/sim/sample.log"), app::builtin_can_layouts().input);
  EXPECT_EQ(c.pairs, app::kLayoutCheckPairs) << "reads no more than it needs";
  EXPECT_EQ(c.jumps, 0U);
  EXPECT_FALSE(c.mismatch());
  // the sample drive in the team's layout, with the team's DBC: no jumps either
  app::CanLayouts team_layouts;
  ASSERT_TRUE(app::load_can_layouts(team(), "car.toml", team_layouts).empty());
  const app::LogLayoutCheck none = app::check_log_layout(src("test/data/sim/sample.log"), team_layouts.input);
  EXPECT_EQ(none.pairs, 0U) << "velest.dbc's inverter identifiers are not the team's";
  EXPECT_FALSE(none.mismatch());
  EXPECT_FALSE(app::check_log_layout("-", app::builtin_can_layouts().input).mismatch()) << "stdin is not read";
  EXPECT_EQ(app::check_log_layout(testing::TempDir() + "no-such.log", app::builtin_can_layouts().input).pairs, 0U);
  // a few jumps (a glitch) are not a layout
  EXPECT_FALSE((app::LogLayoutCheck{2000, 9}).mismatch());
  EXPECT_FALSE((app::LogLayoutCheck{2000, 150}).mismatch());
  EXPECT_TRUE((app::LogLayoutCheck{2000, 200}).mismatch());
}

}  // namespace
