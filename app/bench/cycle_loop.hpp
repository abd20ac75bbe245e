#pragma once
// The loop thread of `velest run` over the sample drive (test/data/sim/sample.log),
// cycle by cycle: the cycle's messages taken from the receive ring (RingFeed),
// zero-order hold, MKF, GRU, output selection and the encoding of the estimate
// and diagnostics frames. The receive thread's work (decode, push) is done
// beforehand; pushing a cycle's ~5 messages into the ring stays in the cycle.
// Shared by bench_cycle (Google Benchmark, timings) and count_cycle (no
// benchmark library, so that the cross builds have it: instruction counts
// under callgrind or qemu-user).
#include <array>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "velest/app/pipeline.hpp"
#include "velest/app/ring_feed.hpp"
#include "velest/app/startup.hpp"
#include "velest/drivers/candump.hpp"

namespace velest::bench_cycle {

namespace app = velest::app;
namespace drv = velest::drivers;
using velest::estimation::TimeNs;

inline std::string src(const std::string& rel) {
  const char* s = std::getenv("VELEST_SOURCE_DIR");
  return std::string{s != nullptr ? s : VELEST_BENCH_SOURCE_DIR} + "/" + rel;
}

// The sample drive as the receive thread hands it over: decoded, stamped.
inline const std::vector<drv::RxSample>& received() {
  static const std::vector<drv::RxSample> f = [] {
    std::vector<drv::RxSample> out;
    drv::CandumpReader r;
    if (!r.open(src("test/data/sim/sample.log").c_str())) {
      std::abort();
    }
    drv::Decoder dec;
    drv::CandumpRecord rec{};
    while (r.next(rec)) {
      const auto d = dec.decode(rec.frame);
      if (d.ok()) {
        drv::RxSample s;
        s.timestamp_ns = rec.timestamp_ns;
        s.counter = d.counter;
        s.message = d.message;
        out.push_back(s);
      }
    }
    return out;
  }();
  return f;
}

struct Loop {
  drv::SpscRing<drv::RxSample, 256> ring;
  std::unique_ptr<app::Pipeline> pipe;
  std::size_t next = 0;
  TimeNs t_first = 0;
  TimeNs t = 0;
  app::RingFeed feed{ring};
  std::array<drv::CanFrame, app::kMaxCycleFrames> out{};
  app::Startup s;

  bool start(const char* policy, const char* precision) {
    static app::GruModel model;  // tens of kB: static storage, as in velest run
    app::StartupOptions o;
    o.policy = app::parse_policy(policy);
    o.precision = std::string{precision} == "fixed" ? app::GruPrecision::kFixed : app::GruPrecision::kFloat;
    if (std::string{policy} == "mkf") {
      o.weights = "";
    }
    if (!app::start_up(o, s, model).empty()) {
      return false;
    }
    const TimeNs p = velest::estimation::kGridPeriodNs;
    t_first = (received().front().timestamp_ns + p - 1) / p * p;
    restart(model);
    return true;
  }
  void restart(app::GruModel& model) {
    pipe = std::make_unique<app::Pipeline>(s.config, model, 0, 0);
    next = 0;
    t = t_first;
  }
  [[nodiscard]] bool at_end() const { return next >= received().size(); }

  // One cycle of the loop thread (the receive thread's pushes included).
  std::size_t cycle() noexcept {
    const auto& f = received();
    while (next < f.size() && f[next].timestamp_ns <= t) {
      (void)ring.try_push(f[next++]);
    }
    (void)feed.feed_until(t, *pipe);
    const std::size_t n = pipe->cycle(t, out);
    t += velest::estimation::kGridPeriodNs;
    return n;
  }
};

// Exactly n cycles (at most the drive's 5000), for callgrind's --toggle-collect.
[[gnu::noinline]] inline std::size_t count_cycles(Loop& loop, std::size_t n) {
  std::size_t frames = 0;
  for (std::size_t i = 0; i < n && !loop.at_end(); ++i) {
    frames += loop.cycle();
  }
  return frames;
}

/// The policy and precision of a --count-cycles / count_cycle name: mkf, float
/// and fixed (gru_with_mkf_fallback), fused and fused_fixed (the default
/// output, the network in the MKF). False for another name.
inline bool parse_which(std::string_view which, const char*& policy, const char*& precision) {
  const bool fused = which == "fused" || which == "fused_fixed";
  if (!(which == "mkf" || which == "float" || which == "fixed" || fused)) {
    return false;
  }
  policy = which == "mkf" ? "mkf" : fused ? "fused" : "gru_with_mkf_fallback";
  precision = which == "fixed" || which == "fused_fixed" ? "fixed" : "float";
  return true;
}

}  // namespace velest::bench_cycle
