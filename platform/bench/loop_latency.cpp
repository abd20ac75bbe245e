// velest-loop-latency: the wake-up latency of velest's periodic loop
// (setup_realtime + PeriodicTimer<MonotonicClock> + run_periodic), measured
// like cyclictest measures its own: after each clock_nanosleep(TIMER_ABSTIME)
// the time since the deadline, in whole microseconds (truncated), into a
// 1 us-bin histogram written in cyclictest's --histfile format, so that one
// script computes both programs' percentiles the same way
// (tools/bench/loop-latency-vs-cyclictest.sh).
//
//   velest-loop-latency [--prio 80] [--policy fifo|other] [--interval-us 5000]
//                       [--seconds 10 | --loops N] [--cpu N] [--histogram-us 100000]
//                       [--histfile PATH] [--work-us 0] [--no-mlock] [--no-dma-latency]
//                       [--main-thread]
// The loop runs in its own thread (as in velest run and cyclictest) unless
// --main-thread.
#include <cinttypes>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "velest/platform/clock.hpp"
#include "velest/platform/latency_histfile.hpp"
#include "velest/platform/loop.hpp"
#include "velest/platform/periodic.hpp"
#include "velest/platform/rt_setup.hpp"
#include "velest/platform/signals.hpp"
#include "velest/platform/telemetry.hpp"

namespace vp = velest::platform;

namespace {
struct Options {
  vp::SchedPolicy policy = vp::SchedPolicy::kFifo;
  int priority = 80;
  std::int64_t interval_us = 5000;
  double seconds = 10.0;
  std::uint64_t loops = 0;
  int cpu = -1;
  std::size_t histogram_us = velest::platform::LatencyHistfile::kDefaultRangeUs;
  std::string histfile;
  std::int64_t work_us = 0;
  bool mlock = true;
  bool dma_latency = true;
  bool main_thread = false;
};

[[noreturn]] void usage(const char* why) {
  std::fprintf(stderr,
               "velest-loop-latency: %s\n"
               "usage: velest-loop-latency [--prio 80] [--policy fifo|other] [--interval-us 5000] [--seconds 10 | "
               "--loops N]\n"
               "                           [--cpu N] [--histogram-us 100000] [--histfile PATH] [--work-us 0] "
               "[--no-mlock] [--no-dma-latency] [--main-thread]\n",
               why);
  std::exit(2);
}

long long to_integer(const char* flag, const char* v, long long lo, long long hi) {
  char* end = nullptr;
  const long long x = std::strtoll(v, &end, 10);
  if (end == v || *end != '\0' || x < lo || x > hi) {
    usage((std::string{flag} + ": expected an integer in " + std::to_string(lo) + ".." + std::to_string(hi) +
           ", got '" + v + "'")
              .c_str());
  }
  return x;
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string_view a{argv[i]};
    const auto value = [&]() -> const char* {
      if (i + 1 >= argc) {
        usage((std::string{a} + " needs a value").c_str());
      }
      return argv[++i];
    };
    if (a == "--prio") {
      o.priority = static_cast<int>(to_integer("--prio", value(), 1, 99));
    } else if (a == "--policy") {
      const auto p = vp::parse_sched_policy(value());
      if (!p) {
        usage("--policy: expected fifo, rr or other");
      }
      o.policy = *p;
    } else if (a == "--interval-us") {
      o.interval_us = to_integer("--interval-us", value(), 50, 10'000'000);
    } else if (a == "--seconds") {
      o.seconds = static_cast<double>(to_integer("--seconds", value(), 1, 86'400));
    } else if (a == "--loops") {
      o.loops = static_cast<std::uint64_t>(to_integer("--loops", value(), 1, 1'000'000'000));
    } else if (a == "--cpu") {
      o.cpu = static_cast<int>(to_integer("--cpu", value(), 0, 4095));
    } else if (a == "--histogram-us") {
      o.histogram_us = static_cast<std::size_t>(to_integer("--histogram-us", value(), 10, 10'000'000));
    } else if (a == "--histfile") {
      o.histfile = value();
    } else if (a == "--work-us") {
      o.work_us = to_integer("--work-us", value(), 0, 10'000'000);
    } else if (a == "--no-mlock") {
      o.mlock = false;
    } else if (a == "--no-dma-latency") {
      o.dma_latency = false;
    } else if (a == "--main-thread") {
      o.main_thread = true;
    } else {
      usage(("unknown argument '" + std::string{a} + "'").c_str());
    }
  }
  if (o.loops == 0) {
    o.loops = static_cast<std::uint64_t>(o.seconds * 1e6 / static_cast<double>(o.interval_us));
  }
  return o;
}
}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  if (const std::string err = vp::install_stop_handlers(); !err.empty()) {
    std::fprintf(stderr, "velest-loop-latency: %s\n", err.c_str());
    return 1;
  }
  // Everything the loop touches is allocated before the RT set-up.
  vp::LatencyHistfile hist{static_cast<std::size_t>(o.histogram_us)};
  vp::MonotonicClock clock;
  const vp::PeriodicConfig config{vp::Period::from_ns(o.interval_us * 1000), 0};
  vp::PeriodicTimer timer{clock, config};
  vp::TimingTelemetry telemetry{config.period.nominal_ns()};

  vp::RtConfig rt;
  rt.policy = o.policy;
  rt.priority = o.priority;
  rt.lock_memory = o.mlock;
  if (o.cpu >= 0) {
    rt.cpus = {o.cpu};
  }
  if (o.dma_latency) {
    rt.cpu_dma_latency_us = 0;
  }
  const std::int64_t work_ns = o.work_us * 1000;
  vp::LoopExit exit = vp::LoopExit::kCycleLimit;
  // The loop thread: real-time set-up, then the loop, as velest run does it.
  const auto loop = [&] {
    const vp::RtReport report = vp::setup_realtime(rt);
    std::fputs(report.to_string().c_str(), stderr);
    timer.start();
    exit = vp::run_periodic(
        timer, vp::process_stop_flag(), telemetry,
        [&](const vp::Tick& t) noexcept {
          hist.record(t);
          while (work_ns > 0 && clock.now_ns() - t.wake_ns < work_ns) {
            // busy compute stand-in; bounded by work_ns
          }
          return true;
        },
        o.loops);
  };
  if (o.main_thread) {
    loop();
  } else {
    std::thread t{loop};
    t.join();
  }

  vp::TimingSnapshot snap;
  if (!telemetry.snapshot(snap)) {
    std::fprintf(stderr, "velest-loop-latency: could not take a consistent snapshot\n");
    return 1;
  }
  std::fputs(vp::format_timing_report(snap).c_str(), stdout);
  if (exit == vp::LoopExit::kStopRequested) {
    std::printf("stopped by signal %d after %" PRIu64 " cycles\n", vp::process_stop_flag().reason(), snap.cycles);
  }
  if (!o.histfile.empty() && !hist.write(o.histfile.c_str(), snap.wake_latency)) {
    std::fprintf(stderr, "velest-loop-latency: cannot write %s: %s\n", o.histfile.c_str(), std::strerror(errno));
    return 1;
  }
  return 0;
}
