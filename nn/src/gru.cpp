#include "velest/nn/gru.hpp"

namespace velest::nn::detail {

std::string capacity_text(std::size_t max_in, std::size_t max_out, std::span<const std::size_t> hidden) {
  std::string s;
  std::size_t in = max_in;
  for (std::size_t l = 0; l < hidden.size(); ++l) {
    s += (l == 0 ? "GRU(<=" : "+GRU(<=") + std::to_string(in) + "-><=" + std::to_string(hidden[l]) + ")";
    in = hidden[l];
  }
  return s + "+Dense(->" + "<=" + std::to_string(max_out) + ")";
}

std::optional<LoadError> check_architecture(const ModelSpec& spec, std::size_t max_in, std::size_t max_out,
                                            std::span<const std::size_t> hidden, std::string_view origin) {
  bool ok = spec.layers.size() == hidden.size() && !spec.inputs.empty() && spec.inputs.size() <= max_in &&
            !spec.outputs.empty() && spec.outputs.size() <= max_out;
  for (std::size_t l = 0; ok && l < hidden.size(); ++l) {
    ok = spec.layers[l].hidden_size >= 1 && spec.layers[l].hidden_size <= hidden[l];
  }
  if (!ok) {
    return LoadError{LoadErrorCode::architecture, std::string{origin} + ": wrong architecture: the file holds " +
                                                      spec.describe() + ", this network is " +
                                                      capacity_text(max_in, max_out, hidden)};
  }
  return std::nullopt;
}

}  // namespace velest::nn::detail
