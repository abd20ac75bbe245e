// libFuzzer target: arbitrary text as a DBC (first half) and a mapping (second
// half) into the run-time loader. Oracle: no crash or sanitizer report; a
// layout that loads is well-formed (sorted IDs, signals inside the frame) and
// decoding any frame with it is safe.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "velest/drivers/codec.hpp"
#include "velest/drivers/dbc_loader.hpp"

using namespace velest::drivers;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view all{reinterpret_cast<const char*>(data), size};
  const std::size_t split = all.find('\x01');
  const std::string_view dbc = all.substr(0, split);
  const std::string_view map = split == std::string_view::npos ? std::string_view{} : all.substr(split + 1);
  static CanLayout layout;
  LayoutLoadError err;
  if (!load_can_layout(dbc, map, layout, err)) {
    return 0;
  }
  for (std::size_t i = 0; i < layout.message_count; ++i) {
    const MessageLayout& m = layout.messages[i];
    if ((i > 0 && layout.messages[i - 1].id >= m.id) || m.dlc > 8 || m.signal_count > kMaxSignals) {
      __builtin_trap();
    }
    Decoder dec{layout};
    CanFrame f{};
    f.id = m.id;
    f.len = m.dlc;
    for (std::uint8_t b = 0; b < 8; ++b) {
      f.data[b] = static_cast<std::uint8_t>(size * (b + 1));
    }
    (void)dec.decode(f);
    SignalValues v{};
    v.fill(1.0);
    (void)encode_values(layout, m.kind, m.instance, v, 1);
  }
  return 0;
}
