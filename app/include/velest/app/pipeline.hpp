#pragma once
/// @file
/// Everything velest does per 5 ms cycle, whatever feeds it: frames (or
/// already decoded messages) in, the estimate and diagnostics frames out.
/// `velest run` feeds it from the SocketCAN ring, `velest replay` from a
/// candump log; both call exactly this code.

#include <array>
#include <span>

#include "velest/app/app_config.hpp"
#include "velest/app/can_layouts.hpp"
#include "velest/app/estimator.hpp"
#include "velest/app/outputs.hpp"
#include "velest/drivers/codec.hpp"
#include "velest/platform/realtime.hpp"

namespace velest::app {

inline constexpr std::size_t kMaxCycleFrames = kEstimateFrames + kDiagnosticsFrames;

class Pipeline {
 public:
  /// `model` may be empty; it and `layouts` must outlive the pipeline.
  Pipeline(const AppConfig& config, GruModel& model, std::uint32_t model_id, std::uint16_t config_id,
           const CanLayouts& layouts = builtin_can_layouts()) noexcept;

  /// A raw frame received at `t_ns`: decoded (errors counted per frame), then pushed.
  VELEST_RT void on_frame(const drivers::CanFrame& frame, estimation::TimeNs t_ns) noexcept;
  /// A message decoded elsewhere (the SocketCAN receive thread).
  VELEST_RT void on_message(const drivers::Message& msg, estimation::TimeNs t_ns) noexcept {
    (void)estimator_.push(msg, t_ns);
  }

  /// The cycle at grid instant `t_ns`. Writes this cycle's frames to `out`
  /// and returns how many (3, or 7 at a diagnostics instant: every
  /// diagnostics_every-th instant of the grid, 10 Hz by default).
  VELEST_RT std::size_t cycle(estimation::TimeNs t_ns, std::array<drivers::CanFrame, kMaxCycleFrames>& out) noexcept;
  /// The same cycle without encoding its frames, for a replay that writes none: the estimate is the
  /// same bit for bit (the frames' alive counters are the grid index, so no encoder state is skipped).
  /// Encoding is 7 % of such a replay's instructions.
  VELEST_RT void cycle_without_frames(estimation::TimeNs t_ns) noexcept {
    (void)estimator_.step(t_ns);
    ++cycles_;
  }

  /// After a gap in the input's time or a jump of its clock: the estimator
  /// starts over (Estimator::reset) and the decoder forgets the alive
  /// counters, so the first frame of each ID after the gap is accepted.
  VELEST_RT void reset() noexcept {
    estimator_.reset();
    decoder_.reset_counters();
  }

  /// Set by the loop before a cycle: timing and bus figures for diagnostics.
  DiagnosticsInput& diagnostics() noexcept { return diag_; }
  /// Whether the cycle at `t_ns` sends diagnostics (and reads diagnostics()): the loop
  /// need not gather its timing summary (a pass over the histograms) in the other cycles.
  [[nodiscard]] bool diagnostics_due(estimation::TimeNs t_ns) const noexcept {
    return static_cast<std::uint64_t>(t_ns / estimation::kGridPeriodNs) % diagnostics_every_ == 0;
  }
  [[nodiscard]] const Estimator& estimator() const noexcept { return estimator_; }
  [[nodiscard]] const drivers::Decoder& decoder() const noexcept { return decoder_; }
  [[nodiscard]] std::uint64_t cycles() const noexcept { return cycles_; }

 private:
  Estimator estimator_;
  drivers::Decoder decoder_;
  OutputEncoder encoder_;
  DiagnosticsInput diag_{};
  std::uint32_t diagnostics_every_;
  std::uint64_t cycles_{0};
};

}  // namespace velest::app
