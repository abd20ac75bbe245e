// velest replay: the pipeline fed from a candump log. Without --realtime the
// clock is simulated (as fast as the machine goes) and the output is
// deterministic; with it, the log is paced on CLOCK_MONOTONIC like the car.
#include "replay.hpp"

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "velest/app/fixed_format.hpp"
#include "velest/app/log_time.hpp"
#include "velest/app/pipeline.hpp"
#include "velest/drivers/candump.hpp"
#include "velest/platform/clock.hpp"
#include "velest/platform/latency_histfile.hpp"
#include "velest/platform/loop.hpp"
#include "velest/platform/periodic.hpp"
#include "velest/platform/signals.hpp"
#include "velest/platform/telemetry.hpp"

namespace velest::app {
namespace {

using estimation::TimeNs;

class CsvSink {
 public:
  bool open(const std::string& path, TimeNs t0) {
    if (path.empty()) {
      return true;
    }
    f_ = std::fopen(path.c_str(), "w");
    if (f_ == nullptr) {
      return false;
    }
    // A write per MiB of rows, not per 4 KiB. The buffer is ours: glibc's setvbuf ignores the size when
    // it is to allocate the buffer itself.
    buffer_ = std::make_unique<char[]>(kBuffer);
    (void)std::setvbuf(f_, buffer_.get(), _IOFBF, kBuffer);
    std::fprintf(f_, "# velest replay estimates v1\n# t0_unix_s: %.6f\n", static_cast<double>(t0) * 1e-9);
    std::fprintf(f_,
                 "t_s,source,vx_m_s,vy_m_s,yaw_rate_rad_s,ax_m_s2,ay_m_s2,valid,vx_std,vy_std,yaw_rate_std,ax_std,"
                 "ay_std,mkf_vx,mkf_vy,mkf_yaw_rate,mkf_ax,mkf_ay,gru_vx,gru_vy,gru_yaw_rate,gru_ax,gru_ay,gru_usable,"
                 "gru_vx_std,gru_vy_std,gru_yaw_rate_std,gru_ax_std,gru_ay_std,network\n");
    t0_ = t0;
    return true;
  }
  void row(const Estimate& e) {
    if (f_ == nullptr) {
      return;
    }
    unsigned valid = 0;
    for (std::size_t i = 0; i < e.valid.size(); ++i) {
      valid |= (e.valid[i] ? 1U : 0U) << i;
    }
    // The columns of printf's "%.3f,%u" then "%.6f" per value; CsvRow writes the same text.
    CsvRow row{f_};
    row.fixed(static_cast<double>(e.t_ns - t0_) * 1e-9, 3);
    row.uint(static_cast<unsigned>(e.source));
    const auto values = [&row](const auto& vs) noexcept { row.fixed(std::span<const double>{vs}, 6); };
    values(e.value);
    row.uint(valid);
    values(e.std_dev);
    values(e.mkf);
    values(e.gru);
    row.uint(e.gru_usable ? 1U : 0U);
    values(e.gru_std);
    row.uint(static_cast<unsigned>(e.network));
    row.end();
  }
  bool close() {
    if (f_ == nullptr) {
      return true;
    }
    const bool ok = std::fflush(f_) == 0 && std::ferror(f_) == 0;
    std::fclose(f_);
    f_ = nullptr;
    return ok;
  }
  ~CsvSink() { close(); }

 private:
  static constexpr std::size_t kBuffer = std::size_t{1} << 20U;
  std::unique_ptr<char[]> buffer_;  // the stream's; outlives it (closed in close())
  std::FILE* f_{nullptr};
  TimeNs t0_{0};
};

// A stream read twice from its start: through recording() every byte taken from the source is kept;
// replaying() gives those bytes again, then the rest of the source. For stdin, which cannot seek.
class RereadStart {
 public:
  explicit RereadStart(std::FILE* source) noexcept : source_{source} {}
  RereadStart(const RereadStart&) = delete;
  RereadStart& operator=(const RereadStart&) = delete;
  ~RereadStart() {
    for (std::FILE* f : {recording_, replaying_}) {
      if (f != nullptr) {
        std::fclose(f);
      }
    }
  }
  std::FILE* recording() { return recording_ = open(); }
  std::FILE* replaying() {
    if (recording_ != nullptr) {
      std::fclose(recording_);  // what its buffer holds is kept already
      recording_ = nullptr;
    }
    replay_ = true;
    replaying_ = open();
    return replaying_;
  }

 private:
  std::FILE* open() {
    const cookie_io_functions_t io{&RereadStart::read, nullptr, nullptr, nullptr};
    return fopencookie(this, "r", io);
  }
  static ssize_t read(void* cookie, char* buf, std::size_t n) {
    auto& self = *static_cast<RereadStart*>(cookie);
    if (self.replay_ && self.pos_ < self.kept_.size()) {
      const std::size_t k = std::min(n, self.kept_.size() - self.pos_);
      std::copy_n(self.kept_.data() + self.pos_, k, buf);
      self.pos_ += k;
      return static_cast<ssize_t>(k);
    }
    const std::size_t got = std::fread(buf, 1, n, self.source_);
    if (!self.replay_) {
      self.kept_.append(buf, got);
    }
    return std::ferror(self.source_) != 0 && got == 0 ? -1 : static_cast<ssize_t>(got);
  }
  std::FILE* source_;
  std::FILE* recording_{nullptr};
  std::FILE* replaying_{nullptr};
  std::string kept_;
  std::size_t pos_{0};
  bool replay_{false};
};

// One replay over any clock: frames stamped up to each deadline (mapped to
// log time by `offset`) go in, the cycle runs, its frames go out.
// --cycles-at: the grid instants to run, sorted, read at start-up (parse_instants).
template <class Clock>
platform::LoopExit replay_loop(Clock& clock, TimeNs grid0_log, TimeNs offset, drivers::CandumpCursor& log,
                               LogTimeGuard& guard, Pipeline& pipe, CsvSink& csv, drivers::CandumpWriter* frames,
                               const std::string& out_iface, platform::TimingTelemetry& telemetry,
                               platform::LatencyHistfile* hist, const std::vector<TimeNs>* cycles_at) {
  platform::PeriodicConfig pc;
  pc.period = platform::Period::from_ns(estimation::kGridPeriodNs);
  platform::PeriodicTimer<Clock> timer{clock, pc};
  timer.start_at(grid0_log + offset);
  std::array<drivers::CanFrame, kMaxCycleFrames> out{};
  std::size_t next_at = 0;
  bool fed_any = false;  // before the first frame there is no state to protect: --t0 may lie well before it
  auto body = [&](const platform::Tick& tick) noexcept -> bool {
    if (hist != nullptr) {
      hist->record(tick);
    }
    // A gap in the log's time, or its clock jumping back: the grid moves to
    // the next frame (log time = clock time - offset) and the pipeline starts over.
    if (fed_any && log.has_next()) {
      if (const TimeNs shift = guard.check(tick.deadline_ns - offset, log.next_timestamp_ns(), log.next_line());
          shift != 0) {
        offset -= shift;
        pipe.reset();
        log.restart_time();
      }
    }
    const TimeNs t = tick.deadline_ns - offset;
    if (cycles_at != nullptr) {  // a period the run skipped: its frames wait for the next cycle
      while (next_at < cycles_at->size() && (*cycles_at)[next_at] < t) {
        ++next_at;
      }
      if (next_at == cycles_at->size()) {
        return false;
      }
      if ((*cycles_at)[next_at] != t) {
        return log.has_next();
      }
    }
    log.feed_until(t, [&pipe, &fed_any](const drivers::CandumpRecord& r) noexcept {
      pipe.on_frame(r.frame, r.timestamp_ns);
      fed_any = true;
    });
    if (frames != nullptr && pipe.diagnostics_due(t)) {  // only the diagnostics frames carry it
      pipe.diagnostics().timing = telemetry.summary();
    }
    pipe.diagnostics().loop_state = drivers::LoopState::kRunning;
    const std::size_t n = frames != nullptr ? pipe.cycle(t, out) : (pipe.cycle_without_frames(t), 0U);
    csv.row(pipe.estimator().estimate());
    if (frames != nullptr) {
      for (std::size_t i = 0; i < n; ++i) {
        frames->write(t, out_iface, out[i]);
      }
    }
    return log.has_next();
  };
  return platform::run_periodic(timer, platform::process_stop_flag(), telemetry, body);
}

}  // namespace

int replay_command(const ReplayOptions& o) {
  static GruModel model;  // static storage: a network is tens of kB
  Startup s;
  if (!start_up_or_report(o.startup, s, model)) {
    return 1;
  }
  if (!o.quiet) {
    std::fprintf(stderr, "velest: %s; output: %s; CAN database %s\n", s.gru_status.c_str(),
                 policy_name(s.config.estimator.policy), s.layouts.source.c_str());
  }

  drivers::CandumpReader log;
  // A log in another CAN layout (a velest-can-1.0 one) decodes without an error into wrong values:
  // stop before replaying it. A file's start is read twice; stdin's bytes are kept as the check reads
  // them and read again by the replay before the rest of the stream.
  LogLayoutCheck layout_check;
  std::optional<RereadStart> in;
  if (o.log == "-") {
    in.emplace(stdin);
    drivers::CandumpReader start;
    start.attach(in->recording());
    layout_check = check_log_layout(start, s.layouts.input);
    log.attach(in->replaying());
  } else {
    if (!log.open(o.log.c_str())) {
      std::fprintf(stderr, "velest: %s: cannot open the log\n", o.log.c_str());
      return 1;
    }
    layout_check = check_log_layout(o.log, s.layouts.input);
  }
  if (layout_check.mismatch()) {
    std::fprintf(stderr, "velest: %s\n", log_layout_error(o.log, layout_check, s.layouts).c_str());
    return 1;
  }
  log.report_to(stderr, o.log.c_str());
  drivers::CandumpCursor cursor{log};
  cursor.set_jump_limit(s.config.max_gap_ns);  // jumps back are the guard's (replay_loop)
  if (!cursor.has_next()) {
    std::fprintf(stderr, "velest: %s: no CAN frames in the log\n", o.log.c_str());
    return 1;
  }
  // Grid instants on multiples of the period in log time (the simulator's truth grid too).
  const TimeNs p = estimation::kGridPeriodNs;
  // The grid: from --t0 (e.g. the simulator's truth t0, so rows line up), else
  // the first multiple of the period at or after the first frame.
  const TimeNs grid0 = o.t0_ns ? *o.t0_ns : (cursor.next_timestamp_ns() + p - 1) / p * p;

  auto pipe = std::make_unique<Pipeline>(s.config, model, s.model_id, s.config_id, s.layouts);
  CsvSink csv;
  if (!csv.open(o.out, grid0)) {
    std::fprintf(stderr, "velest: %s: cannot write\n", o.out.c_str());
    return 1;
  }
  drivers::CandumpWriter frames;
  if (!o.frames.empty() && !frames.open(o.frames.c_str())) {
    std::fprintf(stderr, "velest: %s: cannot write\n", o.frames.c_str());
    return 1;
  }
  (void)platform::install_stop_handlers();

  LogTimeGuard guard{s.config.max_gap_ns, p};
  platform::TimingTelemetry telemetry{p};
  platform::MonotonicClock mono;
  std::optional<std::vector<TimeNs>> cycles_at;
  if (!o.cycles_at.empty()) {
    std::string error;
    cycles_at = read_instants(o.cycles_at, error);
    if (!cycles_at) {
      std::fprintf(stderr, "velest: %s: %s (--cycles-at: grid instants, one per line)\n", o.cycles_at.c_str(),
                   error.c_str());
      return 1;
    }
  }
  std::optional<platform::LatencyHistfile> hist;
  if (o.realtime) {
    if (!o.histfile.empty()) {
      hist.emplace(platform::LatencyHistfile::kDefaultRangeUs);
    }
    // Paced like the bus, so set up like the car ([realtime]).
    bool degraded = false;
    if (!set_up_realtime_or_report(s.config, o.quiet, degraded)) {
      return 1;
    }
    const TimeNs offset = mono.now_ns() + p - grid0;
    replay_loop(mono, grid0, offset, cursor, guard, *pipe, csv, o.frames.empty() ? nullptr : &frames, o.iface,
                telemetry, hist ? &*hist : nullptr, nullptr);
  } else {
    platform::SimulatedClock sim{grid0 - p};
    replay_loop(sim, grid0, 0, cursor, guard, *pipe, csv, o.frames.empty() ? nullptr : &frames, o.iface, telemetry,
                nullptr, cycles_at ? &*cycles_at : nullptr);
  }
  const bool csv_ok = csv.close();
  const bool frames_ok = o.frames.empty() || frames.close();

  const auto& c = pipe->estimator().counters();
  const auto& dec = pipe->decoder();
  log.print_summary();
  // Log time: always said, even with --quiet (the output does not cover the whole log).
  if (guard.gaps() + guard.jumps_back() > 0) {
    std::fprintf(stderr,
                 "velest: %s: %" PRIu64 " gap%s and %" PRIu64
                 " jump%s back in log time beyond [estimator].max_gap_s = %.3f s: the estimator started over "
                 "at each (first at line %zu, stamped %+.6f s from the cycle before it); the output skips them\n",
                 o.log.c_str(), guard.gaps(), guard.gaps() == 1 ? "" : "s", guard.jumps_back(),
                 guard.jumps_back() == 1 ? "" : "s", static_cast<double>(s.config.max_gap_ns) * 1e-9,
                 guard.first_line(), static_cast<double>(guard.first_delta_ns()) * 1e-9);
  }
  if (cursor.out_of_order() > 0) {
    std::fprintf(stderr,
                 "velest: %s: %zu frames stamped earlier than the frame before them (first at line %zu, %.6f s "
                 "back); %zu of them were stamped before a cycle already run and were dropped\n",
                 o.log.c_str(), cursor.out_of_order(), cursor.first_out_of_order_line(),
                 static_cast<double>(cursor.first_out_of_order_step_ns()) * 1e-9, cursor.dropped_late());
  }
  if (!o.quiet && s.config.estimator.policy == OutputPolicy::kFused && pipe->estimator().has_gru()) {
    std::fprintf(stderr,
                 "velest: fused: network updates applied %" PRIu64 ", gated %" PRIu64 ", skipped: not ready %" PRIu64
                 ", stale input %" PRIu64 ", input outside its training range %" PRIu64 ", std above its bound %" PRIu64
                 "\n",
                 c.fused_applied, c.fused_gated, c.fused_not_ready, c.fused_stale_input, c.fused_out_of_range,
                 c.fused_high_variance);
  }
  if (!o.quiet) {
    std::fprintf(
        stderr,
        "velest: replayed %s: %zu frames, %" PRIu64 " cycles (%.1f s), %" PRIu64
        " decode errors, %zu malformed lines;"
        " GRU steps %" PRIu64 " (%" PRIu64 " with a frozen IMU's inputs from the other, %" PRIu64
        " with a silent wheel's from its axle partner), fallbacks to MKF %" PRIu64 ", estimator resets %" PRIu64 "\n",
        o.log.c_str(), log.records(), pipe->cycles(), static_cast<double>(pipe->cycles()) * 0.005, dec.total_errors(),
        log.malformed(), c.gru_steps, c.gru_imu_substituted, c.gru_wheel_substituted, c.fallback_to_mkf, c.resets);
  }
  platform::TimingSnapshot snap;
  if (o.realtime && telemetry.snapshot(snap)) {
    if (!o.quiet) {
      std::fprintf(stderr, "%s", platform::format_timing_report(snap).c_str());
    }
    if (hist && !hist->write(o.histfile.c_str(), snap.wake_latency)) {
      std::fprintf(stderr, "velest: %s: cannot write the histogram\n", o.histfile.c_str());
      return 1;
    }
  }
  if (!csv_ok || !frames_ok) {
    std::fprintf(stderr, "velest: writing the output failed\n");
    return 1;
  }
  return 0;
}

}  // namespace velest::app
