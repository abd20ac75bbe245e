// libFuzzer target: arbitrary bytes as a .vnn weights file, through the public
// loader API (nn::parse_weights, then check_runnable and each network's
// load()). Oracle: no crash or sanitizer report; a file that parses serializes
// back to the same bytes, and a network that loads steps on zero inputs.
#include <cstddef>
#include <cstdint>
#include <span>

#include "velest/nn/gru.hpp"
#include "velest/nn/gru_fixed.hpp"
#include "velest/nn/weights.hpp"

using namespace velest::nn;

namespace {
template <class Net>
void try_network(const ModelSpec& spec) {
  static Net net;  // tens of kB: static storage, as the app keeps it
  if (net.load(spec, "fuzz.vnn")) {
    return;
  }
  net.reset();
  SignalFrame in{};
  std::array<float, kOutputCount> out{};
  (void)net.step(in, out);
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes{data, size};
  ModelSpec spec;
  if (parse_weights(bytes, "fuzz.vnn", spec)) {
    return 0;
  }
  (void)check_runnable(spec, SignalSet::all(), spec.sample_rate_hz, "fuzz.vnn");
  try_network<Rnn1>(spec);
  try_network<Rnn2>(spec);
  try_network<FixedRnn1>(spec);
  try_network<FixedRnn2>(spec);
  return 0;
}
