#include "velest/drivers/codec.hpp"

namespace velest::drivers {
namespace {

constexpr std::uint32_t kIdKeyMask = CanFrame::kEffFlag | CanFrame::kEffMask;

std::uint8_t crc_byte_of(const MessageLayout& m) noexcept { return static_cast<std::uint8_t>(m.crc.start_bit / 8U); }

std::uint32_t arbitration_of(std::uint32_t id) noexcept {
  return (id & CanFrame::kEffFlag) != 0 ? (id & CanFrame::kEffMask) : (id & CanFrame::kSffMask);
}

const FrameStats kNoStats{};

}  // namespace

Decoder::Decoder(const CanLayout& layout, std::uint8_t max_counter_jump) noexcept
    : layout_{&layout}, max_jump_{max_counter_jump == 0 ? std::uint8_t{1} : max_counter_jump} {
  last_counter_.fill(-1);
  standard_row_.fill(-1);
  for (std::uint32_t id = 0; id <= CanFrame::kSffMask; ++id) {
    standard_row_[id] = static_cast<std::int8_t>(layout.find(id));
  }
}

void Decoder::reset_counters() noexcept { last_counter_.fill(-1); }

DecodeResult Decoder::decode(const CanFrame& frame) noexcept {
  DecodeResult r;
  const std::uint32_t key = frame.id & kIdKeyMask;
  const int idx = (frame.error() || frame.remote()) ? -1
                  : key <= CanFrame::kSffMask       ? standard_row_[key]
                                                    : layout_->find(key);
  if (idx < 0) {
    ++unknown_id_;
    r.status = DecodeStatus::kUnknownId;
    return r;
  }
  const auto i = static_cast<std::size_t>(idx);
  const MessageLayout& m = layout_->messages[i];
  FrameStats& st = stats_[i];
  r.message_index = static_cast<std::int8_t>(idx);

  if (frame.len != m.dlc) {
    ++st.wrong_dlc;
    r.status = DecodeStatus::kWrongDlc;
    return r;
  }
  const PayloadWords words = PayloadWords::of(frame.data);
  if (m.crc.present) {
    const auto got = static_cast<std::uint8_t>(extract_raw(words, m.crc));
    if (got != frame_crc(arbitration_of(m.id), frame.data, m.dlc, crc_byte_of(m))) {
      ++st.bad_checksum;
      r.status = DecodeStatus::kBadChecksum;
      return r;
    }
  }
  if (m.counter.present) {
    const auto c = static_cast<std::int16_t>(extract_raw(words, m.counter));
    r.counter = static_cast<std::uint8_t>(c);
    const std::int16_t last = last_counter_[i];
    last_counter_[i] = c;
    if (last >= 0) {
      const auto modulus = static_cast<std::int32_t>(m.counter.raw_max - m.counter.raw_min + 1);
      std::int32_t step = c - last;  // mod modulus: one wrap for counters in their range, no division
      if (step < 0) {
        step += modulus;
      }
      if (step < 0 || step >= modulus) {  // a counter outside its range
        step = ((c - last) % modulus + modulus) % modulus;
      }
      if (step == 0 || step > max_jump_) {
        ++st.bad_counter;
        r.status = DecodeStatus::kBadCounter;
        return r;
      }
      st.lost += static_cast<std::uint64_t>(step - 1);
    }
  }
  SignalValues v{};
  const std::size_t n = m.signal_count < kMaxSignals ? m.signal_count : kMaxSignals;
  for (std::size_t s = 0; s < n; ++s) {
    const SignalLayout& sig = m.signals[s];
    if (!sig.present) {
      continue;
    }
    const std::int64_t raw = extract_raw(words, sig);
    if (raw < sig.raw_min || raw > sig.raw_max) {
      ++st.out_of_range;
      r.status = DecodeStatus::kOutOfRange;
      r.bad_signal = static_cast<std::int8_t>(s);
      return r;
    }
    v[s] = sig.physical(raw);
  }
  ++st.ok;
  r.status = DecodeStatus::kOk;
  r.message = message_from_values(m.kind, m.instance, v);
  return r;
}

const FrameStats& Decoder::stats(int index) const noexcept {
  if (index < 0 || index >= static_cast<int>(layout_->message_count)) {
    return kNoStats;
  }
  return stats_[static_cast<std::size_t>(index)];
}

const FrameStats& Decoder::stats(MessageKind kind, std::uint8_t instance) const noexcept {
  return stats(layout_->index_of(kind, instance));
}

std::uint64_t Decoder::total_errors() const noexcept {
  std::uint64_t n = unknown_id_;
  for (std::size_t i = 0; i < layout_->message_count; ++i) {
    n += stats_[i].errors();
  }
  return n;
}

std::uint64_t Decoder::total_ok() const noexcept {
  std::uint64_t n = 0;
  for (std::size_t i = 0; i < layout_->message_count; ++i) {
    n += stats_[i].ok;
  }
  return n;
}

CanFrame encode_values(const CanLayout& layout, MessageKind kind, std::uint8_t instance, const SignalValues& values,
                       std::uint8_t counter) noexcept {
  CanFrame f{};
  const int idx = layout.index_of(kind, instance);
  if (idx < 0) {
    return f;
  }
  const MessageLayout& m = layout.messages[static_cast<std::size_t>(idx)];
  f.id = m.id;
  f.len = m.dlc;
  const std::size_t n = m.signal_count < kMaxSignals ? m.signal_count : kMaxSignals;
  for (std::size_t s = 0; s < n; ++s) {
    if (m.signals[s].present) {
      insert_raw(f.data, m.signals[s], to_raw(m.signals[s], values[s]));
    }
  }
  if (m.counter.present) {
    const std::int64_t span = m.counter.raw_max - m.counter.raw_min + 1;
    insert_raw(f.data, m.counter, m.counter.raw_min + static_cast<std::int64_t>(counter) % span);
  }
  if (m.crc.present) {
    insert_raw(f.data, m.crc, frame_crc(arbitration_of(m.id), f.data, m.dlc, crc_byte_of(m)));
  }
  return f;
}

void values_of(const Message& msg, SignalValues& out, MessageKind& kind, std::uint8_t& instance) noexcept {
  instance = 0;
  std::visit(
      [&](const auto& m) noexcept {
        using M = std::decay_t<decltype(m)>;
        if constexpr (!std::is_same_v<M, std::monostate>) {
          to_values(m, out);
          kind = M::kKind;
          instance = instance_of(m);
        }
      },
      msg);
}

CanFrame Encoder::encode(const Message& msg) noexcept {
  if (std::holds_alternative<std::monostate>(msg)) {
    return CanFrame{};
  }
  SignalValues v{};
  MessageKind kind{};
  std::uint8_t instance = 0;
  values_of(msg, v, kind, instance);
  return encode_next(kind, instance, v);
}

CanFrame Encoder::encode_sequence(MessageKind kind, std::uint8_t instance, const SignalValues& v,
                                  std::uint64_t sequence) const noexcept {
  const int idx = layout_->index_of(kind, instance);
  if (idx < 0) {
    return CanFrame{};
  }
  const SignalLayout& c = layout_->messages[static_cast<std::size_t>(idx)].counter;
  const auto span = static_cast<std::uint64_t>(c.raw_max - c.raw_min + 1);  // counters are at most 8 bits wide
  return encode_values(*layout_, kind, instance, v, static_cast<std::uint8_t>(c.present ? sequence % span : 0U));
}

CanFrame Encoder::encode_next(MessageKind kind, std::uint8_t instance, const SignalValues& v) noexcept {
  const int idx = layout_->index_of(kind, instance);
  if (idx < 0) {
    return CanFrame{};
  }
  std::uint8_t& c = counters_[static_cast<std::size_t>(idx)];
  const CanFrame f = encode_values(*layout_, kind, instance, v, c);
  c = static_cast<std::uint8_t>(c + 1U);
  return f;
}

}  // namespace velest::drivers
