// The drive's candump log goes through the drivers' codecs: it reads back with
// the drivers' candump reader and decodes without errors (except injected ones).
#include "velest/sim/can_log.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "test_paths.hpp"
#include "velest/drivers/candump.hpp"
#include "velest/drivers/codec.hpp"
#include "velest/sim/drive.hpp"

namespace velest::sim {
namespace {

namespace d = velest::drivers;

std::string tmp(const char* name) { return velest::test::temp_path(name); }

DriveResult drive(std::vector<Fault> faults) {
  DriveSpec s;
  s.name = "can_log_test";
  s.track = TrackKind::kAutocross;
  s.track_seed = 2;
  s.duration_s = 15.0;
  s.faults = std::move(faults);
  return run_drive(s);
}

TEST(CanLog, DecodesWithoutErrorsAndMatchesTheEvents) {
  const DriveResult r = drive({});
  const std::string path = tmp("velest_can_log_test.log");
  const std::size_t n = write_candump(r.events, r.spec.t0_unix_s, path);
  ASSERT_EQ(n, r.events.size());
  d::CandumpReader reader;
  ASSERT_TRUE(reader.open(path.c_str()));
  d::Decoder dec;
  d::CandumpRecord rec;
  std::size_t i = 0;
  std::int64_t last_ns = 0;
  while (reader.next(rec)) {
    ASSERT_LT(i, r.events.size());
    const SensorEvent& e = r.events[i];
    const d::DecodeResult res = dec.decode(rec.frame);
    ASSERT_TRUE(res.ok()) << "frame " << i << ": " << d::to_string(res.status);
    ASSERT_GE(rec.timestamp_ns, last_ns);
    last_ns = rec.timestamp_ns;
    EXPECT_NEAR(static_cast<double>(rec.timestamp_ns) * 1e-9, r.spec.t0_unix_s + e.t_rx_s, 2e-6);
    if (const auto* imu = res.get<d::Imu1>()) {
      EXPECT_EQ(e.stream, Stream::kImu1);
      EXPECT_NEAR(imu->ax_mps2, e.value[0], 0.0011);
      EXPECT_NEAR(imu->yaw_rate_radps, e.value[2], 0.00011);
    } else if (const auto* inv = res.get<d::Inverter>()) {
      EXPECT_EQ(static_cast<int>(e.stream), static_cast<int>(Stream::kInverterFL) + inv->instance);
      EXPECT_NEAR(inv->motor_speed_rpm, e.value[0], 0.5);
      EXPECT_NEAR(inv->motor_torque_nm, e.value[1], 0.0051);
    } else if (const auto* st = res.get<d::Steering>()) {
      EXPECT_EQ(e.stream, Stream::kSteering);
      EXPECT_NEAR(st->road_wheel_angle_rad, e.value[0], 0.00006);
    } else if (const auto* g = res.get<d::GnssVelocity>()) {
      EXPECT_EQ(e.stream, Stream::kGnss);
      EXPECT_NEAR(g->vx_mps, e.value[0], 0.0011);
    }
    ++i;
  }
  EXPECT_EQ(i, r.events.size());
  EXPECT_EQ(reader.malformed(), 0U);
  EXPECT_EQ(dec.total_errors(), 0U);
  std::filesystem::remove(path);
}

TEST(CanLog, InjectedChecksumErrorsAndLossesAreSeenByTheDecoder) {
  const DriveResult r = drive({{FaultKind::kChecksumBurst, static_cast<int>(Stream::kImu1), 5.0, 5.5, 1.0},
                               {FaultKind::kFrameLoss, static_cast<int>(Stream::kSteering), 0.0, 1e9, 0.05}});
  std::size_t bad = 0;
  for (const SensorEvent& e : r.events) {
    bad += e.bad_checksum ? 1U : 0U;
  }
  ASSERT_GT(bad, 90U);
  d::Decoder dec;
  std::size_t checksum_errors = 0;
  for (const SensorEvent& e : r.events) {
    const d::DecodeResult res = dec.decode(to_can_frame(e));
    checksum_errors += res.status == d::DecodeStatus::kBadChecksum ? 1U : 0U;
  }
  EXPECT_EQ(checksum_errors, bad);
  // about 5 % of 3000 steering frames lost, seen as counter gaps
  EXPECT_GT(dec.stats(d::MessageKind::kSteering).lost, 100U);
  EXPECT_LT(dec.stats(d::MessageKind::kSteering).lost, 200U);
}

}  // namespace
}  // namespace velest::sim
