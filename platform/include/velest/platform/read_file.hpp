#pragma once
/// @file
/// Reads a whole file into memory (start-up and tools only: allocates). Every
/// failure is a message, never an exception: a directory, a device or a FIFO
/// where a file was expected, a file larger than the caller accepts, a read
/// error. The message does not repeat the path; callers prefix it.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace velest::platform {

/// 256 MiB: far above any weights, feature or configuration file velest reads.
inline constexpr std::size_t kDefaultMaxFileBytes = std::size_t{256} << 20U;

/// Reads the regular file `path` into `out`. Returns nullopt on success, else
/// why it failed ("is a directory, not a file", "cannot open: <errno text>", ...).
[[nodiscard]] std::optional<std::string> read_file(const std::string& path, std::vector<std::uint8_t>& out,
                                                   std::size_t max_bytes = kDefaultMaxFileBytes);

}  // namespace velest::platform
