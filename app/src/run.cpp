// velest run: the 200 Hz estimator on a SocketCAN interface.
//
// Threads: the drivers' CanReceiver thread reads the bus (recvmmsg, kernel
// stamps), decodes and pushes into the SPSC ring; this thread becomes the
// real-time loop (SCHED_FIFO, locked memory, pinned as configured), moves the
// messages stamped up to each grid instant from the ring into the pipeline
// (RingFeed), runs the cycle and sends its frames without blocking.
#include "run.hpp"

#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <ctime>
#include <memory>
#include <optional>

#include "velest/app/log_time.hpp"
#include "velest/app/pipeline.hpp"
#include "velest/app/ring_feed.hpp"
#include "velest/drivers/can_receiver.hpp"
#include "velest/drivers/socketcan.hpp"
#include "velest/drivers/spsc_ring.hpp"
#include "velest/platform/clock.hpp"
#include "velest/platform/latency_histfile.hpp"
#include "velest/platform/loop.hpp"
#include "velest/platform/periodic.hpp"
#include "velest/platform/sd_notify.hpp"
#include "velest/platform/signals.hpp"
#include "velest/platform/telemetry.hpp"

namespace velest::app {
namespace {

using estimation::TimeNs;

// Kernel receive stamps are CLOCK_REALTIME; the loop sleeps on
// CLOCK_MONOTONIC. Grid instants are put on the stamps' time base with the
// offset between the two, measured at start; a step of the wall clock later
// moves the grid by whole periods (clock_step_shift, log_time.hpp).
//
// One reading brackets CLOCK_REALTIME between two CLOCK_MONOTONIC reads; its
// window is how far apart they are. A thread preempted between the reads (a
// loaded machine, a virtual one) gets a wide window and an offset wrong by up
// to that much: a grid off by 3 ms sends every estimate "before" its instant.
struct OffsetReading {
  TimeNs offset_ns{0};
  TimeNs window_ns{0};
};

OffsetReading read_offset() noexcept {
  timespec m0{};
  timespec rt{};
  timespec m1{};
  clock_gettime(CLOCK_MONOTONIC, &m0);
  clock_gettime(CLOCK_REALTIME, &rt);
  clock_gettime(CLOCK_MONOTONIC, &m1);
  const auto ns = [](const timespec& t) { return static_cast<TimeNs>(t.tv_sec) * 1'000'000'000 + t.tv_nsec; };
  return {ns(rt) - (ns(m0) + (ns(m1) - ns(m0)) / 2), ns(m1) - ns(m0)};
}

// At start: the reading with the narrowest window of many (start-up, not the loop).
TimeNs realtime_minus_monotonic() noexcept {
  OffsetReading best = read_offset();
  for (int i = 0; i < 1000 && best.window_ns > 2'000; ++i) {
    const OffsetReading r = read_offset();
    if (r.window_ns < best.window_ns) {
      best = r;
    }
  }
  return best.offset_ns;
}

// In the loop: one reading, or nullopt when its window is wider than 100 us,
// so a preemption is never taken for a clock step.
std::optional<TimeNs> realtime_minus_monotonic_checked() noexcept {
  constexpr TimeNs kMaxWindowNs = 100'000;
  const OffsetReading r = read_offset();
  if (r.window_ns > kMaxWindowNs) {
    return std::nullopt;
  }
  return r.offset_ns;
}

constexpr int kMaxRtPriority = 99;           // SCHED_FIFO's highest on Linux
constexpr std::size_t kRingCapacity = 4096;  // 20 ms of a saturated 1 Mbit/s bus is ~160 frames

}  // namespace

int run_command(const RunOptions& o) {
  static GruModel model;  // static storage: a network is tens of kB
  Startup s;
  if (!start_up_or_report(o.startup, s, model)) {
    return 1;
  }
  const std::string iface = o.can.empty() ? s.config.can.interface : o.can;
  static drivers::SpscRing<drivers::RxSample, kRingCapacity> ring;
  drivers::CanReceiver rx{ring, s.layouts.input};
  drivers::CanReceiver::Options ro;
  ro.iface = iface;
  ro.rcvbuf_bytes = s.config.can.rcvbuf_bytes;
  // The receive thread runs one priority above the loop: its work per frame is
  // short, and the loop then finds in the ring every frame stamped before its
  // instant, even on one CPU (else frames arriving during a cycle wait for it).
  // Where RLIMIT_RTPRIO allows only the loop's priority, it gets that.
  if (s.config.realtime.policy != platform::SchedPolicy::kOther) {
    ro.rt_priority = std::min(s.config.realtime.priority + 1, kMaxRtPriority);
    ro.rt_priority_fallback = s.config.realtime.priority;
  }
  if (rx.start(ro) != drivers::CanOpenError::kNone) {
    std::fprintf(stderr, "velest: %s\n", rx.error_text());
    return 1;
  }
  drivers::SocketCan tx;
  drivers::SocketCan::Config tc;
  tc.iface = iface;
  tc.receive = false;
  tc.error_frames = false;
  if (tx.open(tc) != drivers::CanOpenError::kNone) {
    std::fprintf(stderr, "velest: %s\n", tx.error_text());
    return 1;
  }
  if (const auto err = platform::install_stop_handlers(); !err.empty()) {
    std::fprintf(stderr, "velest: %s\n", err.c_str());
    return 1;
  }

  auto pipe = std::make_unique<Pipeline>(s.config, model, s.model_id, s.config_id, s.layouts);
  bool degraded = false;
  if (!set_up_realtime_or_report(s.config, o.quiet, degraded)) {
    return 1;
  }
  if (!o.quiet) {
    std::fprintf(stderr, "velest: %s; output: %s; on %s (%s receive stamps, receive thread %s %d); CAN database %s\n",
                 s.gru_status.c_str(), policy_name(s.config.estimator.policy), iface.c_str(),
                 rx.timestamping() ? "kernel" : "user-space", rx.rt_priority() > 0 ? "SCHED_FIFO" : "SCHED_OTHER",
                 rx.rt_priority(), s.layouts.source.c_str());
  }

  platform::MonotonicClock clock;
  platform::PeriodicConfig pc;
  pc.period = platform::Period::from_ns(estimation::kGridPeriodNs);
  platform::PeriodicTimer<platform::MonotonicClock> timer{clock, pc};
  platform::TimingTelemetry telemetry{estimation::kGridPeriodNs};
  std::optional<platform::LatencyHistfile> histfile;  // allocated here, before the loop
  if (!o.histfile.empty()) {
    histfile.emplace(platform::LatencyHistfile::kDefaultRangeUs);
  }
  platform::SystemdNotifier notifier = platform::SystemdNotifier::from_environment();
  const drivers::LoopState state = degraded ? drivers::LoopState::kDegraded : drivers::LoopState::kRunning;
  std::array<drivers::CanFrame, kMaxCycleFrames> out{};
  std::uint64_t tx_failed = 0;

  RingFeed feed{ring, s.config.max_gap_ns};
  TimeNs offset = realtime_minus_monotonic();
  std::uint64_t clock_steps = 0;
  auto body = [&](const platform::Tick& tick) noexcept -> bool {
    if (histfile) {
      histfile->record(tick);
    }
    // The wall clock was stepped: the grid follows the stamps' clock (a whole
    // number of periods, keeping its phase) and the estimator starts over, as
    // held samples and new ones no longer share a time base.
    const std::optional<TimeNs> measured = realtime_minus_monotonic_checked();
    if (const TimeNs shift = measured ? clock_step_shift(offset, *measured, estimation::kGridPeriodNs) : 0;
        shift != 0) {
      offset += shift;
      ++clock_steps;
      pipe->reset();
      feed.restart_time();
    }
    const TimeNs t = tick.deadline_ns + offset;
    (void)feed.feed_until(t, *pipe);
    const drivers::RxCounters c = rx.counters();
    DiagnosticsInput& d = pipe->diagnostics();
    if (pipe->diagnostics_due(t)) {
      d.timing = telemetry.summary();
    }
    d.loop_state = c.state == drivers::BusState::kActive || c.state == drivers::BusState::kUnknown
                       ? state
                       : drivers::LoopState::kDegraded;
    d.decode_errors = c.decode_errors;
    d.bus_errors = c.error_frames;
    d.ring_overflows = c.ring_overflows;
    const std::size_t n = pipe->cycle(t, out);
    for (std::size_t i = 0; i < n; ++i) {
      const auto r = tx.send(out[i]);
      tx_failed += (r == drivers::TxResult::kDropped || r == drivers::TxResult::kDown) ? 1U : 0U;
    }
    (void)notifier.ping_watchdog_if_due(tick.wake_ns);
    return true;
  };
  if (!notifier.error().empty()) {
    std::fprintf(stderr, "velest: systemd notification disabled: %s\n", notifier.error().c_str());
  }
  (void)notifier.ready();
  // Grid instants on multiples of the period in the receive stamps' time base
  // (CLOCK_REALTIME), as `velest replay` puts them in log time: a capture of
  // the bus replays on the very same grid.
  const TimeNs p = estimation::kGridPeriodNs;
  const TimeNs first = ((clock.now_ns() + offset) / p + 2) * p;
  timer.start_at(first - offset);
  if (!o.quiet) {
    std::fprintf(stderr, "velest: 5 ms grid from %lld.%09lld s (receive-stamp time)\n",
                 static_cast<long long>(first / 1'000'000'000), static_cast<long long>(first % 1'000'000'000));
  }
  const auto exit = platform::run_periodic(timer, platform::process_stop_flag(), telemetry, body, o.max_cycles);
  (void)notifier.stopping();
  rx.stop();

  const auto c = rx.counters();
  const auto& ec = pipe->estimator().counters();
  std::fprintf(stderr,
               "velest: stopped (%s) after %" PRIu64 " cycles: %" PRIu64 " frames received, %" PRIu64
               " decode errors, %" PRIu64 " ring overflows, %" PRIu64 " kernel drops, %" PRIu64 " outages; %" PRIu64
               " frames not sent; %" PRIu64 " frames held for the next cycle, %" PRIu64
               " late into the ring;"
               " GRU steps %" PRIu64 " (%" PRIu64 " with a frozen IMU's inputs from the other, %" PRIu64
               " with a silent wheel's from its axle partner), fallbacks to MKF %" PRIu64 "; estimator resets %" PRIu64
               " (%" PRIu64 " silences beyond [estimator].max_gap_s, %" PRIu64 " wall-clock steps), %" PRIu64
               " frames stamped beyond max_gap_s ahead dropped\n",
               exit == platform::LoopExit::kStopRequested ? "signal" : "cycle limit", pipe->cycles(), c.frames,
               c.decode_errors, c.ring_overflows, c.kernel_drops, c.outages, tx_failed, feed.held_back(),
               feed.late_into_ring(), ec.gru_steps, ec.gru_imu_substituted, ec.gru_wheel_substituted,
               ec.fallback_to_mkf, ec.resets, feed.gaps(), clock_steps, feed.dropped_far_ahead());
  platform::TimingSnapshot snap;
  if (telemetry.snapshot(snap)) {
    std::fprintf(stderr, "%s", platform::format_timing_report(snap).c_str());
    if (histfile && !histfile->write(o.histfile.c_str(), snap.wake_latency)) {
      std::fprintf(stderr, "velest: %s: cannot write the histogram\n", o.histfile.c_str());
      return 1;
    }
  }
  return 0;
}

}  // namespace velest::app
