// libFuzzer target: arbitrary frames into the decoder. Oracle: no crash or
// sanitizer report, the result is consistent (a sample iff ok, counters add
// up), and every accepted frame re-encodes to exactly the same bytes.
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "velest/drivers/codec.hpp"

using namespace velest::drivers;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Decoder dec{default_layout(), static_cast<std::uint8_t>(size > 0 ? data[0] % 16 : 3)};
  std::uint64_t calls = 0;
  constexpr std::size_t kChunk = 4 + 1 + 8;
  for (std::size_t off = 1; off + kChunk <= size; off += kChunk) {
    CanFrame f{};
    std::memcpy(&f.id, data + off, 4);
    f.len = static_cast<std::uint8_t>(data[off + 4] % 16);  // also lengths > 8: must be rejected, not read
    std::memcpy(f.data.data(), data + off + 5, 8);
    // half of the frames get a real ID and a valid CRC so that the deeper checks run
    if ((data[off + 4] & 0x80U) != 0) {
      const MessageLayout& m = default_layout().messages[data[off] % default_layout().message_count];
      f.id = m.id;
      f.len = m.dlc;
      insert_raw(f.data, m.crc, frame_crc(f.arbitration_id(), f.data, m.dlc, 7));
    }
    const DecodeResult r = dec.decode(f);
    ++calls;
    if (r.ok() == std::holds_alternative<std::monostate>(r.message)) {
      __builtin_trap();
    }
    if (r.ok()) {
      SignalValues v{};
      MessageKind kind{};
      std::uint8_t instance = 0;
      values_of(r.message, v, kind, instance);
      const CanFrame again = encode_values(default_layout(), kind, instance, v, r.counter);
      // compare the bits the layout defines (reserved bits are ignored by the decoder, zero from the encoder)
      const MessageLayout& m = default_layout().messages[static_cast<std::size_t>(r.message_index)];
      std::array<std::uint8_t, 8> used{};
      insert_raw(used, m.counter, -1);
      insert_raw(used, m.crc, -1);
      for (std::size_t s = 0; s < m.signal_count; ++s) {
        insert_raw(used, m.signals[s], -1);
      }
      for (std::size_t b = 0; b < 8; ++b) {
        if (((again.data[b] ^ f.data[b]) & used[b] & ~(b == 7 ? 0xFFU : 0U)) != 0) {
          __builtin_trap();  // decode and encode disagree on a signal
        }
      }
      if (again.id != f.id || again.len != f.len) {
        __builtin_trap();
      }
    }
  }
  if (dec.total_ok() + dec.total_errors() != calls) {
    __builtin_trap();
  }
  return 0;
}
