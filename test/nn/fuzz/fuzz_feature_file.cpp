// libFuzzer target: arbitrary bytes as a .vfeat feature file
// (nn::decode_feature_file). Oracle: no crash or sanitizer report; a file that
// decodes encodes back to exactly the same bytes.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>

#include "velest/nn/feature_file.hpp"

using namespace velest::nn;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes{data, size};
  FeatureTable t;
  if (decode_feature_file(bytes, "fuzz.vfeat", t)) {
    return 0;
  }
  const auto again = encode_feature_file(t);
  if (again.size() != size || !std::equal(again.begin(), again.end(), bytes.begin())) {
    std::abort();
  }
  return 0;
}
