// Replay of a candump log through the receive pipeline into the ring, with
// simulated time; error-frame classification; SocketCAN's clear errors.
#include <gtest/gtest.h>
#include <linux/can/error.h>

#include <cstdio>
#include <string>

#include "velest/drivers/can_receiver.hpp"

using namespace velest::drivers;

namespace {

// A short drive log at the DBC's rates: IMU1/steering 200 Hz, IMU2 125 Hz, 4 inverters 100 Hz.
std::size_t write_drive_log(const std::string& path, int ms) {
  CandumpWriter w;
  EXPECT_TRUE(w.open(path.c_str()));
  Encoder enc;
  const std::int64_t t0 = 1'700'000'000'000'000'000LL;
  for (int t = 0; t < ms; ++t) {
    const std::int64_t ts = t0 + std::int64_t{t} * 1'000'000;
    if (t % 5 == 0) {
      w.write(ts, "can0", enc.encode(Imu1{.ax_mps2 = 0.01F * float(t)}));
      w.write(ts, "can0", enc.encode(Steering{.road_wheel_angle_rad = 0.1F}));
    }
    if (t % 8 == 0) {
      w.write(ts, "can0", enc.encode(Imu2{.yaw_rate_radps = 0.2F}));
    }
    if (t % 10 == 0) {
      for (std::uint8_t k = 0; k < 4; ++k) {
        w.write(ts, "can0", enc.encode(Inverter{.instance = k, .motor_speed_rpm = 1000.0F * float(k)}));
      }
    }
    if (t % 10 == 3) {
      w.write(ts, "can1", enc.encode(OpticalVelocity{.vx_mps = 10.0F}));  // another interface
    }
  }
  const std::size_t n = w.written();
  EXPECT_TRUE(w.close());
  return n;
}

}  // namespace

TEST(Replay, DeliversEveryFrameInSimulatedTime) {
  const std::string path = ::testing::TempDir() + "velest_replay_test.log";
  const std::size_t written = write_drive_log(path, 1000);
  SpscRing<RxSample, 64> ring;
  ReplaySource replay{ring};
  ASSERT_TRUE(replay.open(path.c_str(), nullptr));
  std::size_t samples = 0;
  std::size_t imu1 = 0;
  std::int64_t last_ts = 0;
  bool in_time = true;
  for (std::int64_t sim = 0; !replay.finished() && sim < 2'000'000'000; sim += 5'000'000) {  // the 200 Hz loop
    replay.pump_until(sim);
    RxSample s;
    while (ring.try_pop(s)) {
      if (s.kind != RxKind::kMessage) {
        continue;
      }
      ++samples;
      imu1 += std::holds_alternative<Imu1>(s.message) ? 1U : 0U;
      in_time = in_time && s.timestamp_ns - replay.first_timestamp_ns() <= sim && s.timestamp_ns >= last_ts;
      last_ts = s.timestamp_ns;
      EXPECT_EQ(s.source, TimestampSource::kLog);
    }
  }
  EXPECT_TRUE(replay.finished());
  EXPECT_TRUE(in_time);
  EXPECT_EQ(samples, written);
  EXPECT_EQ(imu1, 200U);
  const RxCounters c = replay.counters();
  EXPECT_EQ(c.decoded, written);
  EXPECT_EQ(c.decode_errors, 0U);
  EXPECT_EQ(c.ring_overflows, 0U);
  std::remove(path.c_str());
}

TEST(Replay, FullRingStallsInsteadOfDropping) {
  const std::string path = ::testing::TempDir() + "velest_replay_stall.log";
  const std::size_t written = write_drive_log(path, 300);
  SpscRing<RxSample, 8> ring;
  ReplaySource replay{ring};
  ASSERT_TRUE(replay.open(path.c_str(), nullptr));
  replay.only_interface("can0");
  std::size_t samples = 0;
  int rounds = 0;
  while (!replay.finished() && rounds < 10000) {
    replay.pump_until(10'000'000'000);  // everything is due: the ring is the limit
    RxSample s;
    while (ring.try_pop(s)) {
      samples += s.kind == RxKind::kMessage ? 1U : 0U;
    }
    ++rounds;
  }
  EXPECT_GT(rounds, 10);
  EXPECT_EQ(samples, written - 30);  // the 30 can1 frames are filtered out
  EXPECT_EQ(ring.overflows(), 0U);
  std::remove(path.c_str());
}

TEST(Replay, BadLinesAndBadFramesAreCountedNotFatal) {
  const std::string path = ::testing::TempDir() + "velest_replay_bad.log";
  std::FILE* f = std::fopen(path.c_str(), "w");
  ASSERT_NE(f, nullptr);
  std::array<char, 64> line{};
  const CanFrame good = encode(Imu1{}, 0);
  CanFrame bad_crc = encode(Imu1{}, 1);
  bad_crc.data[0] ^= 1;
  CanFrame unknown{};
  unknown.id = 0x7AB;
  unknown.len = 1;
  CanFrame busoff{};
  busoff.id = CanFrame::kErrFlag | CAN_ERR_BUSOFF;
  busoff.len = 8;
  for (const CanFrame& fr : {good, bad_crc, unknown, busoff}) {
    const std::size_t n = format_candump_line(1'000'000'000, "can0", fr, line.data(), line.size());
    std::fwrite(line.data(), 1, n, f);
    std::fputs("not a candump line\n", f);
  }
  std::fclose(f);
  SpscRing<RxSample, 16> ring;
  ReplaySource replay{ring};
  ASSERT_TRUE(replay.open(path.c_str(), nullptr));
  replay.pump_until(1'000'000'000);
  EXPECT_TRUE(replay.finished());
  EXPECT_EQ(replay.reader().malformed(), 4U);
  EXPECT_EQ(replay.reader().issues()[1].line, 4U);
  const RxCounters c = replay.counters();
  EXPECT_EQ(c.frames, 4U);
  EXPECT_EQ(c.decoded, 1U);
  EXPECT_EQ(c.decode_errors, 2U);
  EXPECT_EQ(c.unknown_id, 1U);
  EXPECT_EQ(c.error_frames, 1U);
  EXPECT_EQ(c.bus_off, 1U);
  EXPECT_EQ(c.state, BusState::kBusOff);
  std::remove(path.c_str());
}

TEST(ErrorFrames, Classification) {
  CanFrame f{};
  f.len = 8;
  EXPECT_FALSE(classify_error_frame(f).bus_off);  // not an error frame
  f.id = CanFrame::kErrFlag | CAN_ERR_BUSOFF;
  EXPECT_TRUE(classify_error_frame(f).bus_off);
  f.id = CanFrame::kErrFlag | CAN_ERR_CRTL;
  f.data[1] = CAN_ERR_CRTL_TX_PASSIVE;
  f.data[6] = 130;
  f.data[7] = 5;
  ErrorFrameInfo e = classify_error_frame(f);
  EXPECT_TRUE(e.error_passive);
  EXPECT_FALSE(e.error_warning);
  EXPECT_EQ(e.tx_errors, 130);
  EXPECT_EQ(e.rx_errors, 5);
  f.data[1] = CAN_ERR_CRTL_RX_WARNING;
  EXPECT_TRUE(classify_error_frame(f).error_warning);
  f.data[1] = CAN_ERR_CRTL_ACTIVE;
  EXPECT_TRUE(classify_error_frame(f).back_to_active);
  f.id = CanFrame::kErrFlag | CAN_ERR_RESTARTED;
  EXPECT_TRUE(classify_error_frame(f).restarted);
  f.id = CanFrame::kErrFlag | CAN_ERR_PROT | CAN_ERR_ACK;
  e = classify_error_frame(f);
  EXPECT_TRUE(e.protocol);
  EXPECT_TRUE(e.no_ack);
}

// On a host without CAN the error says so; on one with CAN, that the interface is missing.
TEST(SocketCanErrors, ClearErrorForMissingInterfaceOrMissingCan) {
  SocketCan s;
  SocketCan::Config cfg;
  cfg.iface = "velestnone7";
  const CanOpenError e = s.open(cfg);
  ASSERT_TRUE(e == CanOpenError::kNoCanSupport || e == CanOpenError::kNoSuchInterface);
  EXPECT_FALSE(s.is_open());
  const std::string text = s.error_text();
  if (e == CanOpenError::kNoSuchInterface) {
    EXPECT_EQ(text, "CAN interface 'velestnone7' does not exist");
  } else {
    EXPECT_NE(text.find("kernel without CAN"), std::string::npos) << text;
  }
  cfg.iface = "a-name-that-is-far-too-long";
  EXPECT_EQ(s.open(cfg), CanOpenError::kBadName);
  EXPECT_EQ(s.send(CanFrame{}), TxResult::kDown);

  SpscRing<RxSample, 8> ring;
  CanReceiver rx{ring};
  CanReceiver::Options opt;
  opt.iface = "velestnone7";
  EXPECT_NE(rx.start(opt), CanOpenError::kNone);
  EXPECT_FALSE(rx.running());
  EXPECT_GT(std::string(rx.error_text()).size(), 10U);
}
