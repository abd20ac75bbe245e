#pragma once
/// @file
/// The loop's side of the receive ring (`velest run`): each cycle moves the
/// messages the receive thread decoded into the pipeline, in order, up to the
/// cycle's grid instant. A message stamped after that instant (it arrived
/// between the deadline and the loop's wake-up) waits for the next cycle, so
/// that the zero-order hold sees exactly what `velest replay` and the feature
/// extraction for training see: samples stamped at or before each instant.
/// With `max_gap_ns` set (velest run), a message waits for its cycle however
/// late the loop woke (a loop 70 ms late on a loaded machine still puts each
/// message in the cycle `velest replay` puts it in); one stamped more than
/// max_gap_ns ahead (from before a step of the stamps' clock, which the loop
/// detects itself, or garbage) is dropped and counted. Without it, one stamped
/// more than kMaxHoldNs ahead is not held back: it goes in now, and the
/// zero-order hold counts it as future-stamped.
/// A message stamped more than `max_gap_ns` after the one before it (the bus
/// was silent that long) resets the pipeline before it goes in, as
/// `velest replay` does at a gap in a log (log_time.hpp).

#include <cstddef>
#include <cstdint>
#include <limits>

#include "velest/app/pipeline.hpp"
#include "velest/drivers/can_receiver.hpp"
#include "velest/drivers/spsc_ring.hpp"
#include "velest/platform/realtime.hpp"

namespace velest::app {

class RingFeed {
 public:
  static constexpr estimation::TimeNs kMaxHoldNs = 4 * estimation::kGridPeriodNs;

  /// `ring` must outlive the feed; this thread must be its only consumer.
  /// `max_gap_ns` <= 0: no gap detection.
  explicit RingFeed(drivers::SpscRingRef<drivers::RxSample>& ring, estimation::TimeNs max_gap_ns = 0) noexcept
      : ring_{&ring}, max_gap_{max_gap_ns} {}

  /// Moves every message stamped at or before `t_ns` into `pipe`; returns how
  /// many. Bounded: at most the ring's capacity plus the one held back.
  VELEST_RT std::size_t feed_until(estimation::TimeNs t_ns, Pipeline& pipe) noexcept {
    std::size_t n = 0;
    const estimation::TimeNs previous = previous_t_;
    previous_t_ = t_ns;
    if (held_) {
      if (!take(held_sample_, t_ns, previous, pipe, n)) {
        return n;
      }
      held_ = false;
    }
    for (std::size_t i = ring_->capacity(); i > 0 && ring_->try_pop(held_sample_); --i) {
      if (!take(held_sample_, t_ns, previous, pipe, n)) {
        held_ = true;
        ++held_back_;
        break;
      }
    }
    return n;
  }

  /// Messages that arrived after their cycle's grid instant and went into the next cycle.
  [[nodiscard]] std::uint64_t held_back() const noexcept { return held_back_; }
  /// Messages stamped at or before an earlier cycle's instant that reached the
  /// ring only after that cycle had read it (the receive thread was late):
  /// they go into the current cycle, where a replay of the capture puts them
  /// into the earlier one.
  [[nodiscard]] std::uint64_t late_into_ring() const noexcept { return late_into_ring_; }
  /// Silences longer than max_gap_ns after which the pipeline was reset.
  [[nodiscard]] std::uint64_t gaps() const noexcept { return gaps_; }
  /// Messages stamped more than max_gap_ns after their cycle's instant: dropped.
  [[nodiscard]] std::uint64_t dropped_far_ahead() const noexcept { return dropped_far_ahead_; }

  /// The grid was re-based (a step of the stamps' clock): forget the previous
  /// instants and stamps, so the next message is neither late nor after a gap.
  VELEST_RT void restart_time() noexcept {
    previous_t_ = std::numeric_limits<estimation::TimeNs>::min();
    have_last_ = false;
  }

 private:
  // False: `s` is for a later cycle.
  VELEST_RT bool take(const drivers::RxSample& s, estimation::TimeNs t_ns, estimation::TimeNs previous_t_ns,
                      Pipeline& pipe, std::size_t& n) noexcept {
    if (max_gap_ > 0 && s.timestamp_ns - t_ns > max_gap_) {
      ++dropped_far_ahead_;
      return true;
    }
    if (s.timestamp_ns > t_ns && (max_gap_ > 0 || s.timestamp_ns <= t_ns + kMaxHoldNs)) {
      return false;
    }
    if (max_gap_ > 0 && have_last_ && s.timestamp_ns - last_stamp_ > max_gap_) {
      ++gaps_;
      pipe.reset();
    }
    if (!have_last_ || s.timestamp_ns > last_stamp_) {
      last_stamp_ = s.timestamp_ns;
    }
    have_last_ = true;
    late_into_ring_ += s.timestamp_ns <= previous_t_ns ? 1U : 0U;
    if (s.kind == drivers::RxKind::kMessage) {
      pipe.on_message(s.message, s.timestamp_ns);
      ++n;
    }
    return true;
  }

  drivers::SpscRingRef<drivers::RxSample>* ring_;
  drivers::RxSample held_sample_{};
  bool held_{false};
  estimation::TimeNs previous_t_{std::numeric_limits<estimation::TimeNs>::min()};
  estimation::TimeNs max_gap_;
  estimation::TimeNs last_stamp_{0};
  bool have_last_{false};
  std::uint64_t held_back_{0};
  std::uint64_t late_into_ring_{0};
  std::uint64_t gaps_{0};
  std::uint64_t dropped_far_ahead_{0};
};

}  // namespace velest::app
