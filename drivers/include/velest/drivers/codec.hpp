#pragma once
/// @file
/// Encoders and decoders of velest's CAN messages. Heap-free, noexcept, bounded
/// time (a fixed number of signals per frame, a binary search over the IDs).
///
///     CanFrame f = velest::drivers::encode(Imu1{.ax_mps2 = 1.0F}, counter);   // default layout
///     Decoder dec;                                  // one per receiving thread
///     DecodeResult r = dec.decode(f);
///     if (const Imu1* imu = r.get<Imu1>()) { ... }  else count/log to_string(r.status)
///
/// Encoders clamp every signal to its DBC range ([min|max]; NaN encodes as the
/// value nearest 0) and mask the counter to its field. Decoding checks, in this
/// order: identifier known, DLC, CRC, alive counter, signal ranges; the first
/// failure is the result and is counted for that frame.

#include <array>
#include <cstdint>
#include <variant>

#include "velest/drivers/can_frame.hpp"
#include "velest/drivers/can_layout.hpp"
#include "velest/drivers/velest_db.hpp"
#include "velest/platform/realtime.hpp"

namespace velest::drivers {

enum class DecodeStatus : std::uint8_t {
  kOk,
  kUnknownId,    ///< not in the layout (also: remote frames, error frames, unexpected 11/29-bit form)
  kWrongDlc,     ///< length differs from the layout's DLC
  kBadChecksum,  ///< CRC-8 mismatch
  kBadCounter,   ///< alive counter repeated (frozen sender) or jumped by more than max_counter_jump
  kOutOfRange,   ///< a signal outside its [min|max]; DecodeResult::bad_signal says which
};
inline constexpr std::size_t kDecodeStatusCount = 6;

[[nodiscard]] constexpr const char* to_string(DecodeStatus s) noexcept {
  switch (s) {
    case DecodeStatus::kOk:
      return "ok";
    case DecodeStatus::kUnknownId:
      return "unknown id";
    case DecodeStatus::kWrongDlc:
      return "wrong dlc";
    case DecodeStatus::kBadChecksum:
      return "bad checksum";
    case DecodeStatus::kBadCounter:
      return "bad counter";
    case DecodeStatus::kOutOfRange:
      return "out of range";
  }
  return "?";
}

struct DecodeResult {
  DecodeStatus status{DecodeStatus::kUnknownId};
  std::int8_t message_index{-1};  ///< row in the layout, -1 for an unknown identifier
  std::int8_t bad_signal{-1};     ///< kOutOfRange: canonical index of the first offending signal
  std::uint8_t counter{};         ///< the frame's alive counter (when the frame has one and was found)
  Message message{};              ///< the sample when status == kOk, else std::monostate

  [[nodiscard]] bool ok() const noexcept { return status == DecodeStatus::kOk; }
  /// The decoded message if it is an M, else nullptr.
  template <class M>
  [[nodiscard]] const M* get() const noexcept {
    return std::get_if<M>(&message);
  }
};

/// Per-frame counters, one set per layout row.
struct FrameStats {
  std::uint64_t ok{};
  std::uint64_t wrong_dlc{};
  std::uint64_t bad_checksum{};
  std::uint64_t bad_counter{};
  std::uint64_t out_of_range{};
  std::uint64_t lost{};  ///< frames missing according to accepted counter gaps
  [[nodiscard]] std::uint64_t errors() const noexcept { return wrong_dlc + bad_checksum + bad_counter + out_of_range; }
};

/// Frame -> typed message. Holds the per-frame alive-counter state and error
/// counts, so use one Decoder per stream (it is not thread-safe).
class Decoder {
 public:
  /// A counter step of 1..max_counter_jump is accepted (step - 1 frames are counted
  /// as lost); a repeat, or a bigger jump, is kBadCounter and resynchronises.
  static constexpr std::uint8_t kDefaultMaxCounterJump = 3;

  /// Decodes by `layout`, which must outlive the decoder and stay as it is (its identifiers are indexed here).
  explicit Decoder(const CanLayout& layout = default_layout(),
                   std::uint8_t max_counter_jump = kDefaultMaxCounterJump) noexcept;

  VELEST_RT [[nodiscard]] DecodeResult decode(const CanFrame& frame) noexcept;

  /// Forget the alive counters (e.g. after a bus outage): the next frame of each ID is accepted.
  VELEST_RT void reset_counters() noexcept;

  [[nodiscard]] const CanLayout& layout() const noexcept { return *layout_; }
  /// Counters of layout row `index` (0 <= index < layout().message_count).
  [[nodiscard]] const FrameStats& stats(int index) const noexcept;
  /// Counters of the frame carrying kind/instance (a zero set if there is no such frame).
  [[nodiscard]] const FrameStats& stats(MessageKind kind, std::uint8_t instance = 0) const noexcept;
  [[nodiscard]] std::uint64_t unknown_id() const noexcept { return unknown_id_; }
  /// Every decode error so far (unknown IDs included).
  [[nodiscard]] std::uint64_t total_errors() const noexcept;
  [[nodiscard]] std::uint64_t total_ok() const noexcept;

 private:
  const CanLayout* layout_;
  std::uint8_t max_jump_;
  std::uint64_t unknown_id_{};
  std::array<FrameStats, kMaxMessages> stats_{};
  std::array<std::int16_t, kMaxMessages> last_counter_{};  // -1: none yet
  // The layout row of each 11-bit identifier (-1: none), filled from the layout once: a lookup per frame
  // instead of its binary search (29-bit identifiers still search).
  std::array<std::int8_t, CanFrame::kSffMask + 1> standard_row_{};
};

/// Which of the message kind's frames `msg` is (0 for a kind with one frame).
template <class M>
VELEST_RT [[nodiscard]] constexpr std::uint8_t instance_of(const M& msg) noexcept {
  if constexpr (M::kInstances > 1) {
    return msg.instance;
  } else {
    return 0;
  }
}

/// Frame for the values of `kind`/`instance` using `layout` (len 0, id 0 if the layout has no such frame).
VELEST_RT [[nodiscard]] CanFrame encode_values(const CanLayout& layout, MessageKind kind, std::uint8_t instance,
                                               const SignalValues& values, std::uint8_t counter) noexcept;

/// Encodes any message struct with the default layout (drivers/velest.dbc).
template <class M>
VELEST_RT [[nodiscard]] CanFrame encode(const M& msg, std::uint8_t counter) noexcept {
  SignalValues v{};
  to_values(msg, v);
  return encode_values(default_layout(), M::kKind, instance_of(msg), v, counter);
}

/// Encoder that keeps the alive counter of every frame (for transmitters: the
/// app's outputs, the simulator). Not thread-safe: one per transmitting thread.
class Encoder {
 public:
  explicit Encoder(const CanLayout& layout = default_layout()) noexcept : layout_{&layout} {}

  template <class M>
  VELEST_RT [[nodiscard]] CanFrame encode(const M& msg) noexcept {
    SignalValues v{};
    to_values(msg, v);
    return encode_next(M::kKind, instance_of(msg), v);
  }
  /// Same, with the alive counter taken from `sequence` (modulo the counter's
  /// range) instead of the frame's own count: e.g. a periodic sender's cycle
  /// index, so that a skipped cycle shows to receivers as a counter jump.
  template <class M>
  VELEST_RT [[nodiscard]] CanFrame encode(const M& msg, std::uint64_t sequence) noexcept {
    SignalValues v{};
    to_values(msg, v);
    return encode_sequence(M::kKind, instance_of(msg), v, sequence);
  }
  /// Same, for a Message variant (std::monostate gives an empty frame, len 0 and id 0).
  VELEST_RT [[nodiscard]] CanFrame encode(const Message& msg) noexcept;

 private:
  VELEST_RT CanFrame encode_next(MessageKind kind, std::uint8_t instance, const SignalValues& v) noexcept;
  VELEST_RT CanFrame encode_sequence(MessageKind kind, std::uint8_t instance, const SignalValues& v,
                                     std::uint64_t sequence) const noexcept;
  const CanLayout* layout_;
  std::array<std::uint8_t, kMaxMessages> counters_{};
};

/// Physical values of any message (for the Message variant).
VELEST_RT void values_of(const Message& msg, SignalValues& out, MessageKind& kind, std::uint8_t& instance) noexcept;

}  // namespace velest::drivers
