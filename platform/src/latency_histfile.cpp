#include "velest/platform/latency_histfile.hpp"

#include <cinttypes>

namespace velest::platform {

bool LatencyHistfile::write(std::FILE* f, const Histogram& wake) const {
  std::fprintf(f, "# Histogram\n");
  std::uint64_t total = overflows_;
  for (std::size_t i = 0; i < bins_.size(); ++i) {
    std::fprintf(f, "%06zu %06" PRIu32 "\n", i, bins_[i]);
    total += bins_[i];
  }
  std::fprintf(f, "# Total: %09" PRIu64 "\n# Min Latencies: %05lld\n# Avg Latencies: %05lld\n", total,
               static_cast<long long>(wake.min() / 1000), static_cast<long long>(wake.mean() / 1000.0));
  std::fprintf(f, "# Max Latencies: %05lld\n# Histogram Overflows: %05" PRIu64 "\n",
               static_cast<long long>(wake.max() / 1000), overflows_);
  return std::ferror(f) == 0;
}

bool LatencyHistfile::write(const char* path, const Histogram& wake) const {
  std::FILE* f = std::fopen(path, "w");
  if (f == nullptr) {
    return false;
  }
  const bool ok = write(f, wake);
  return std::fclose(f) == 0 && ok;
}

}  // namespace velest::platform
