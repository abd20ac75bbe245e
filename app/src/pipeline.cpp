#include "velest/app/pipeline.hpp"

namespace velest::app {

Pipeline::Pipeline(const AppConfig& config, GruModel& model, std::uint32_t model_id, std::uint16_t config_id,
                   const CanLayouts& layouts) noexcept
    : estimator_{config.car, config.mkf, config.estimator, model},
      decoder_{layouts.input},
      encoder_{layouts.output},
      diagnostics_every_{config.diagnostics_every} {
  diag_.model_id = model_id;
  diag_.config_id = config_id;
  diag_.nn_precision =
      config.gru.precision == GruPrecision::kFixed ? drivers::NnPrecision::kFixed : drivers::NnPrecision::kFloat;
}

void Pipeline::on_frame(const drivers::CanFrame& frame, estimation::TimeNs t_ns) noexcept {
  const drivers::DecodeResult r = decoder_.decode(frame);
  if (r.ok()) {
    (void)estimator_.push(r.message, t_ns);
  }
}

std::size_t Pipeline::cycle(estimation::TimeNs t_ns, std::array<drivers::CanFrame, kMaxCycleFrames>& out) noexcept {
  const Estimate& e = estimator_.step(t_ns);
  std::array<drivers::CanFrame, kEstimateFrames> est{};
  encoder_.estimate(e, est);
  std::size_t n = 0;
  for (const auto& f : est) {
    out[n++] = f;
  }
  // Diagnostics at the grid instants whose index is a multiple of
  // diagnostics_every, their alive counter the index / diagnostics_every: a
  // receiver (and the bench test) knows which instant each one reports, even
  // when a late cycle sends it after later instants; a skipped one shows as a
  // counter jump.
  if (diagnostics_due(t_ns)) {
    const auto index = static_cast<std::uint64_t>(t_ns / estimation::kGridPeriodNs);
    // decode errors: the loop's (receive thread) plus this pipeline's own decoder's
    DiagnosticsInput d = diag_;
    d.decode_errors += decoder_.total_errors();
    std::array<drivers::CanFrame, kDiagnosticsFrames> diag{};
    encoder_.diagnostics(estimator_, d, index / diagnostics_every_, diag);
    for (const auto& f : diag) {
      // A frame the output layout lacks (velest-can-1.0's DBC has no VELEST_DIAG_NETWORK_RUN) is not sent.
      if (f.id != 0 || f.len != 0) {
        out[n++] = f;
      }
    }
  }
  ++cycles_;
  return n;
}

}  // namespace velest::app
