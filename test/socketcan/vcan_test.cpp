// Real SocketCAN against the kernel CAN stack on vcan0/vcan1 (needs a kernel
// with vcan: on hosts without CAN, the `uml` test runs this binary inside
// user-mode-linux, see uml-run.sh). Root is needed to take interfaces down/up.
// Never asserts latency: UML is slow per system call.
#include <gtest/gtest.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "velest/drivers/can_receiver.hpp"

extern char** environ;

using namespace velest::drivers;
using namespace std::chrono_literals;

namespace {

int sh(const std::string& cmd) { return std::system(cmd.c_str()); }

std::unique_ptr<SocketCan> open_tx(const char* iface) {
  auto tx = std::make_unique<SocketCan>();
  SocketCan::Config cfg;
  cfg.iface = iface;
  cfg.receive = false;
  EXPECT_EQ(tx->open(cfg), CanOpenError::kNone) << tx->error_text();
  return tx;
}

// Pops everything until `pred(counters)` holds or `timeout` passes.
template <class Pred>
bool drain_until(SpscRingRef<RxSample>& ring, const CanReceiver& rx, std::vector<RxSample>& got, Pred pred,
                 std::chrono::milliseconds timeout = 5000ms) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    RxSample s;
    while (ring.try_pop(s)) {
      got.push_back(s);
    }
    if (pred(rx.counters())) {
      while (ring.try_pop(s)) {
        got.push_back(s);
      }
      return true;
    }
    if (std::chrono::steady_clock::now() > end) {
      return false;
    }
    std::this_thread::sleep_for(2ms);
  }
}

class Vcan : public ::testing::Test {
 protected:
  void SetUp() override {
    if (sh("ip link show vcan0 >/dev/null 2>&1") != 0) {
      GTEST_FAIL() << "vcan0 missing: run under test/socketcan/uml-run.sh or create vcan0/vcan1";
    }
  }
};

}  // namespace

TEST_F(Vcan, SendReceiveEveryInputFrame) {
  SpscRing<RxSample, 256> ring;
  CanReceiver rx{ring};
  ASSERT_EQ(rx.start({.iface = "vcan0"}), CanOpenError::kNone) << rx.error_text();
  EXPECT_TRUE(rx.timestamping());
  auto tx_owner = open_tx("vcan0");
  SocketCan& tx = *tx_owner;
  Encoder enc;
  int sent = 0;
  for (int k = 0; k < 5; ++k) {
    EXPECT_EQ(tx.send(enc.encode(Imu1{.ax_mps2 = 1.5F})), TxResult::kSent);
    EXPECT_EQ(tx.send(enc.encode(Imu2{.ay_mps2 = -2.0F})), TxResult::kSent);
    for (std::uint8_t w = 0; w < 4; ++w) {
      EXPECT_EQ(tx.send(enc.encode(Inverter{.instance = w, .motor_speed_rpm = 100.0F * w})), TxResult::kSent);
    }
    EXPECT_EQ(tx.send(enc.encode(Steering{.road_wheel_angle_rad = 0.05F})), TxResult::kSent);
    EXPECT_EQ(tx.send(enc.encode(OpticalVelocity{.vx_mps = 12.0F})), TxResult::kSent);
    EXPECT_EQ(tx.send(enc.encode(GnssVelocity{.vx_mps = 12.1F, .num_satellites = 9})), TxResult::kSent);
    // velest's own outputs are not subscribed by default
    EXPECT_EQ(tx.send(enc.encode(EstimateVelocity{.vx_mps = 3.0F})), TxResult::kSent);
    sent += 9;
  }
  std::vector<RxSample> got;
  ASSERT_TRUE(drain_until(ring, rx, got, [&](const RxCounters& c) { return c.decoded >= std::uint64_t(sent); }));
  std::this_thread::sleep_for(100ms);
  RxSample s;
  while (ring.try_pop(s)) {
    got.push_back(s);
  }
  int messages = 0;
  int inverters = 0;
  for (const RxSample& r : got) {
    if (r.kind != RxKind::kMessage) {
      continue;
    }
    ++messages;
    EXPECT_FALSE(std::holds_alternative<EstimateVelocity>(r.message));
    if (const Inverter* inv = std::get_if<Inverter>(&r.message)) {
      EXPECT_FLOAT_EQ(inv->motor_speed_rpm, 100.0F * inv->instance);
      ++inverters;
    }
    if (const Imu1* imu = std::get_if<Imu1>(&r.message)) {
      EXPECT_FLOAT_EQ(imu->ax_mps2, 1.5F);
    }
  }
  EXPECT_EQ(messages, sent);
  EXPECT_EQ(inverters, 20);
  const RxCounters c = rx.counters();
  EXPECT_EQ(c.frames, std::uint64_t(sent));  // the kernel filter kept 0x400 out
  EXPECT_EQ(c.decode_errors, 0U);
  EXPECT_EQ(c.state, BusState::kActive);
  rx.stop();
}

TEST_F(Vcan, KernelFiltersPassOnlyTheConsumedIds) {
  SocketCan rx;
  const std::array<std::uint32_t, 2> ids{0x100, 0x1234567 | CanFrame::kEffFlag};
  SocketCan::Config cfg;
  cfg.iface = "vcan0";
  cfg.rx_ids = ids;
  cfg.error_frames = false;
  ASSERT_EQ(rx.open(cfg), CanOpenError::kNone) << rx.error_text();
  auto tx_owner = open_tx("vcan0");
  SocketCan& tx = *tx_owner;
  CanFrame f{};
  f.len = 1;
  for (const std::uint32_t id : {0x100U, 0x101U, 0x7FFU, 0x100U | CanFrame::kEffFlag, 0x100U | CanFrame::kRtrFlag,
                                 0x1234567U | CanFrame::kEffFlag, 0x1234568U | CanFrame::kEffFlag, 0x100U}) {
    f.id = id;
    EXPECT_EQ(tx.send(f), TxResult::kSent);
  }
  std::array<RxFrame, 16> out{};
  std::vector<std::uint32_t> seen;
  const auto end = std::chrono::steady_clock::now() + 1500ms;
  while (std::chrono::steady_clock::now() < end) {
    const int n = rx.receive(out, 100);
    ASSERT_GE(n, 0);
    for (int i = 0; i < n; ++i) {
      seen.push_back(out[std::size_t(i)].frame.id);
    }
  }
  ASSERT_EQ(seen.size(), 3U);
  EXPECT_EQ(seen[0], 0x100U);
  EXPECT_EQ(seen[1], 0x1234567U | CanFrame::kEffFlag);
  EXPECT_EQ(seen[2], 0x100U);
}

TEST_F(Vcan, TimestampsArePresentAndMonotonic) {
  SocketCan rx;
  SocketCan::Config cfg;
  cfg.iface = "vcan0";
  ASSERT_EQ(rx.open(cfg), CanOpenError::kNone) << rx.error_text();
  auto tx_owner = open_tx("vcan0");
  SocketCan& tx = *tx_owner;
  constexpr int kFrames = 300;
  CanFrame f = encode(Imu1{}, 0);
  std::vector<RxFrame> got;
  std::array<RxFrame, SocketCan::kBatch> out{};
  const std::int64_t before =
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
  for (int k = 0; k < kFrames; ++k) {
    f = encode(Imu1{.ax_mps2 = float(k) * 0.01F}, std::uint8_t(k));
    ASSERT_NE(tx.send(f), TxResult::kDown);
    if (k % 10 == 9) {
      std::this_thread::sleep_for(1ms);
    }
    if (k % 50 == 49) {  // read in batches: recvmmsg takes several frames per call
      for (int n = rx.receive(out, 0); n > 0; n = rx.receive(out, 0)) {
        got.insert(got.end(), out.begin(), out.begin() + n);
      }
    }
  }
  while (tx.flush() > 0) {
    std::this_thread::sleep_for(1ms);
  }
  const auto end = std::chrono::steady_clock::now() + 2000ms;
  while (got.size() < std::size_t(kFrames) && std::chrono::steady_clock::now() < end) {
    const int n = rx.receive(out, 50);
    for (int i = 0; i < n; ++i) {
      got.push_back(out[std::size_t(i)]);
    }
  }
  const std::int64_t after =
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
  ASSERT_EQ(got.size(), std::size_t(kFrames));
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_TRUE(got[i].source == TimestampSource::kSoftware || got[i].source == TimestampSource::kHardware)
        << to_string(got[i].source);
    EXPECT_GE(got[i].timestamp_ns, before);
    EXPECT_LE(got[i].timestamp_ns, after);
    if (i > 0) {
      EXPECT_GE(got[i].timestamp_ns, got[i - 1].timestamp_ns) << "frame " << i;
    }
  }
  EXPECT_GT(rx.stats().rx_batches, 0U);
  EXPECT_LT(rx.stats().rx_batches, std::uint64_t(kFrames));  // recvmmsg read several at once
  EXPECT_EQ(rx.stats().rx_no_stamps, 0U);
}

// A slow "bus": a token-bucket qdisc on vcan1 makes the kernel refuse frames
// with ENOBUFS. send() must never block; refused frames are queued and retried.
TEST_F(Vcan, TransmitIntoAFullQueueNeverBlocks) {
  ASSERT_EQ(sh("tc qdisc replace dev vcan1 root tbf rate 20kbit burst 1kb limit 2kb"), 0);
  SocketCan rx;
  SocketCan::Config rcfg;
  rcfg.iface = "vcan1";
  rcfg.rcvbuf_bytes = 1 << 20;
  ASSERT_EQ(rx.open(rcfg), CanOpenError::kNone) << rx.error_text();
  SocketCan tx;
  SocketCan::Config tcfg;
  tcfg.iface = "vcan1";
  tcfg.receive = false;
  tcfg.sndbuf_bytes = 4096;
  ASSERT_EQ(tx.open(tcfg), CanOpenError::kNone) << tx.error_text();

  constexpr int kBurst = 3000;
  int sent = 0;
  int queued = 0;
  int dropped = 0;
  auto slowest = std::chrono::nanoseconds{0};
  std::array<RxFrame, SocketCan::kBatch> out{};
  std::uint64_t received = 0;
  auto read_rx = [&] {
    for (int n = rx.receive(out, 0); n > 0; n = rx.receive(out, 0)) {
      received += std::uint64_t(n);
    }
  };
  for (int k = 0; k < kBurst; ++k) {
    if (k % 16 == 0) {
      read_rx();  // keep the receiver's socket buffer from overflowing
    }
    const CanFrame f = encode(Steering{.road_wheel_angle_rad = 0.0001F * float(k % 100)}, std::uint8_t(k));
    const auto t0 = std::chrono::steady_clock::now();
    const TxResult r = tx.send(f);
    slowest = std::max(slowest, std::chrono::steady_clock::now() - t0);
    sent += r == TxResult::kSent ? 1 : 0;
    queued += r == TxResult::kQueued ? 1 : 0;
    dropped += r == TxResult::kDropped ? 1 : 0;
    ASSERT_NE(r, TxResult::kDown);
  }
  // a blocking send would wait for the bucket (~10 ms per 2 kB); 200 ms is far above one system call in UML
  EXPECT_LT(slowest, 200ms) << "send() blocked";
  EXPECT_GT(tx.stats().tx_buffer_full, 0U) << "the qdisc never refused a frame";
  EXPECT_GT(queued, 0);
  const auto end = std::chrono::steady_clock::now() + 5000ms;
  while (tx.flush() > 0 && std::chrono::steady_clock::now() < end) {
    read_rx();
    std::this_thread::sleep_for(2ms);
  }
  EXPECT_EQ(tx.tx_pending(), 0U);
  const SocketCanStats& st = tx.stats();
  EXPECT_EQ(st.tx_frames, st.tx_retried + std::uint64_t(sent));
  EXPECT_EQ(std::uint64_t(sent + queued + dropped), std::uint64_t(kBurst));
  EXPECT_EQ(st.tx_dropped, std::uint64_t(dropped));
  // every frame the kernel accepted reaches the receiver, in order
  const auto rend = std::chrono::steady_clock::now() + 5000ms;
  while (received < st.tx_frames && std::chrono::steady_clock::now() < rend) {
    const int n = rx.receive(out, 50);
    ASSERT_GE(n, 0);
    received += std::uint64_t(n);
  }
  EXPECT_EQ(received, st.tx_frames);
  EXPECT_EQ(rx.stats().rx_kernel_drops, 0U);
  std::printf("tx burst: %d frames, %llu ENOBUFS/EAGAIN answers, %d queued, %d dropped, slowest send %lld us\n", kBurst,
              static_cast<unsigned long long>(st.tx_buffer_full), queued, dropped,
              static_cast<long long>(std::chrono::duration_cast<std::chrono::microseconds>(slowest).count()));
  EXPECT_EQ(sh("tc qdisc del dev vcan1 root"), 0);
}

TEST_F(Vcan, SurvivesInterfaceDownUpAndRecreation) {
  SpscRing<RxSample, 256> ring;
  CanReceiver rx{ring};
  ASSERT_EQ(rx.start({.iface = "vcan1", .reopen_interval_ms = 50}), CanOpenError::kNone) << rx.error_text();
  std::vector<RxSample> got;
  Encoder enc;
  auto send_some = [&](int n) {
    auto tx_owner = open_tx("vcan1");
    SocketCan& tx = *tx_owner;
    for (int k = 0; k < n; ++k) {
      EXPECT_EQ(tx.send(enc.encode(Imu1{.ax_mps2 = 2.0F})), TxResult::kSent);
    }
  };
  send_some(10);
  ASSERT_TRUE(drain_until(ring, rx, got, [](const RxCounters& c) { return c.decoded >= 10; }));

  ASSERT_EQ(sh("ip link set vcan1 down"), 0);
  ASSERT_TRUE(drain_until(ring, rx, got, [](const RxCounters& c) { return c.outages >= 1; }));
  EXPECT_EQ(rx.counters().state, BusState::kDown);
  std::this_thread::sleep_for(200ms);  // stays down for a while: no reopen yet
  EXPECT_EQ(rx.counters().reopens, 0U);
  ASSERT_EQ(sh("ip link set vcan1 up"), 0);
  ASSERT_TRUE(drain_until(ring, rx, got, [](const RxCounters& c) { return c.reopens >= 1; }));
  std::this_thread::sleep_for(50ms);
  send_some(10);
  ASSERT_TRUE(drain_until(ring, rx, got, [](const RxCounters& c) { return c.decoded >= 20; }));

  // the interface disappears and comes back under the same name (a USB adapter re-plugged)
  ASSERT_EQ(sh("ip link del vcan1"), 0);
  ASSERT_TRUE(drain_until(ring, rx, got, [](const RxCounters& c) { return c.outages >= 2; }));
  ASSERT_EQ(sh("ip link add dev vcan1 type vcan && ip link set vcan1 up"), 0);
  ASSERT_TRUE(drain_until(ring, rx, got, [](const RxCounters& c) { return c.reopens >= 2; }));
  std::this_thread::sleep_for(50ms);
  send_some(10);
  ASSERT_TRUE(drain_until(ring, rx, got, [](const RxCounters& c) { return c.decoded >= 30; }));

  const RxCounters c = rx.counters();
  EXPECT_EQ(c.outages, 2U);
  EXPECT_EQ(c.reopens, 2U);
  EXPECT_EQ(c.decode_errors, 0U);  // counters resynchronised after each outage
  EXPECT_EQ(c.state, BusState::kActive);
  int down_events = 0;
  for (const RxSample& s : got) {
    down_events += (s.kind == RxKind::kBusState && s.bus_state == BusState::kDown) ? 1 : 0;
  }
  EXPECT_EQ(down_events, 2);
  rx.stop();
}

TEST_F(Vcan, MissingInterfaceIsAClearError) {
  SpscRing<RxSample, 8> ring;
  CanReceiver rx{ring};
  EXPECT_EQ(rx.start({.iface = "vcan9"}), CanOpenError::kNoSuchInterface);
  EXPECT_STREQ(rx.error_text(), "CAN interface 'vcan9' does not exist");
  EXPECT_FALSE(rx.running());
  SocketCan s;
  SocketCan::Config cfg;
  cfg.iface = "lo";
  EXPECT_EQ(s.open(cfg), CanOpenError::kNotCan) << s.error_text();
}

// Error frames as a controller driver would raise them (vcan echoes what a raw
// socket sends, and the kernel delivers CAN_ERR_FLAG frames to error subscribers).
TEST_F(Vcan, ReportsBusOffErrorPassiveAndRestart) {
  SpscRing<RxSample, 64> ring;
  CanReceiver rx{ring};
  ASSERT_EQ(rx.start({.iface = "vcan0"}), CanOpenError::kNone) << rx.error_text();
  auto tx_owner = open_tx("vcan0");
  SocketCan& tx = *tx_owner;
  CanFrame e{};
  e.len = 8;
  e.id = CanFrame::kErrFlag | CAN_ERR_CRTL;
  e.data[1] = CAN_ERR_CRTL_TX_PASSIVE;
  ASSERT_EQ(tx.send(e), TxResult::kSent);
  e = CanFrame{};
  e.len = 8;
  e.id = CanFrame::kErrFlag | CAN_ERR_BUSOFF;
  ASSERT_EQ(tx.send(e), TxResult::kSent);
  e.id = CanFrame::kErrFlag | CAN_ERR_RESTARTED;
  ASSERT_EQ(tx.send(e), TxResult::kSent);
  std::vector<RxSample> got;
  ASSERT_TRUE(drain_until(ring, rx, got, [](const RxCounters& c) { return c.error_frames >= 3; }))
      << "error frames did not arrive";
  const RxCounters c = rx.counters();
  EXPECT_EQ(c.error_passive, 1U);
  EXPECT_EQ(c.bus_off, 1U);
  EXPECT_EQ(c.restarts, 1U);
  EXPECT_EQ(c.state, BusState::kActive);
  std::vector<BusState> states;
  for (const RxSample& s : got) {
    if (s.kind == RxKind::kBusState) {
      states.push_back(s.bus_state);
    }
  }
  ASSERT_EQ(states.size(), 3U);
  EXPECT_EQ(states[0], BusState::kPassive);
  EXPECT_EQ(states[1], BusState::kBusOff);
  EXPECT_EQ(states[2], BusState::kActive);
  rx.stop();
}

// canplayer plays one of our logs (written with our encoders and CandumpWriter,
// logged as can0) into vcan0 at the log's real rate; the driver receives every
// frame with zero ring drops and zero kernel drops.
TEST_F(Vcan, CanplayerLogArrivesCompletely) {
  const std::string log = ::testing::TempDir() + "velest_canplayer.log";
  std::size_t written = 0;
  {
    CandumpWriter w;
    ASSERT_TRUE(w.open(log.c_str()));
    Encoder enc;
    const std::int64_t t0 = 1'700'000'000'000'000'000LL;
    for (int ms = 0; ms < 2000; ++ms) {  // 2 s of a drive at the DBC's rates: 1045 frames/s
      const std::int64_t ts = t0 + std::int64_t{ms} * 1'000'000;
      const float t = float(ms) * 1e-3F;
      if (ms % 5 == 0) {
        w.write(ts, "can0", enc.encode(Imu1{.ax_mps2 = t, .ay_mps2 = -t, .yaw_rate_radps = 0.1F * t}));
        w.write(ts, "can0", enc.encode(Steering{.road_wheel_angle_rad = 0.01F * t}));
      }
      if (ms % 8 == 0) {
        w.write(ts, "can0", enc.encode(Imu2{.ax_mps2 = t}));
      }
      if (ms % 10 == 0) {
        for (std::uint8_t k = 0; k < 4; ++k) {
          w.write(ts, "can0", enc.encode(Inverter{.instance = k, .motor_speed_rpm = 500.0F * t}));
        }
        w.write(ts, "can0", enc.encode(OpticalVelocity{.vx_mps = t}));
      }
      if (ms % 50 == 0) {
        w.write(ts, "can0", enc.encode(GnssVelocity{.vx_mps = t}));
      }
    }
    written = w.written();
    ASSERT_TRUE(w.close());
  }
  SpscRing<RxSample, 1024> ring;
  CanReceiver rx{ring};
  ASSERT_EQ(rx.start({.iface = "vcan0"}), CanOpenError::kNone) << rx.error_text();

  const std::string arg_log = log;
  std::vector<std::string> args{"canplayer", "-I", arg_log, "vcan0=can0"};
  std::vector<char*> argv;
  for (std::string& a : args) {
    argv.push_back(a.data());
  }
  argv.push_back(nullptr);
  pid_t pid = 0;
  const auto t_start = std::chrono::steady_clock::now();
  ASSERT_EQ(posix_spawnp(&pid, "canplayer", nullptr, nullptr, argv.data(), environ), 0) << "canplayer not found";
  // the consumer: a 200 Hz-like loop popping the ring
  std::size_t samples = 0;
  std::int64_t last_ts = 0;
  bool monotonic = true;
  int status = 0;
  bool exited = false;
  const auto deadline = t_start + 30s;
  while (std::chrono::steady_clock::now() < deadline) {
    RxSample s;
    while (ring.try_pop(s)) {
      if (s.kind == RxKind::kMessage) {
        ++samples;
        monotonic = monotonic && s.timestamp_ns >= last_ts;
        last_ts = s.timestamp_ns;
      }
    }
    if (!exited && waitpid(pid, &status, WNOHANG) == pid) {
      exited = true;
    }
    if (exited && rx.counters().frames >= written) {
      break;
    }
    std::this_thread::sleep_for(5ms);
  }
  const double played_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  RxSample s;
  while (ring.try_pop(s)) {
    samples += s.kind == RxKind::kMessage ? 1U : 0U;
  }
  ASSERT_TRUE(exited) << "canplayer did not finish";
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  const RxCounters c = rx.counters();
  EXPECT_EQ(c.frames, written);
  EXPECT_EQ(c.decoded, written);
  EXPECT_EQ(samples, written);
  EXPECT_EQ(c.decode_errors, 0U);  // counters and CRCs intact: nothing lost or reordered
  EXPECT_EQ(c.ring_overflows, 0U);
  EXPECT_EQ(c.kernel_drops, 0U);
  EXPECT_TRUE(monotonic);
  EXPECT_GE(played_s, 1.9) << "canplayer should play at the log's real rate";
  std::printf("canplayer: %zu frames in %.2f s, ring overflows %llu, kernel drops %llu\n", written, played_s,
              static_cast<unsigned long long>(c.ring_overflows), static_cast<unsigned long long>(c.kernel_drops));
  rx.stop();
  std::remove(log.c_str());
}
