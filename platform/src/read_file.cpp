#include "velest/platform/read_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace velest::platform {
namespace {

class Fd {
 public:
  explicit Fd(int fd) noexcept : fd_{fd} {}
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  ~Fd() {
    if (fd_ >= 0) {
      ::close(fd_);
    }
  }
  [[nodiscard]] int get() const noexcept { return fd_; }

 private:
  int fd_;
};

}  // namespace

std::optional<std::string> read_file(const std::string& path, std::vector<std::uint8_t>& out, std::size_t max_bytes) {
  out.clear();
  const Fd fd{::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK)};  // O_NONBLOCK: a FIFO does not hang open()
  if (fd.get() < 0) {
    return std::string{"cannot open: "} + std::strerror(errno);
  }
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0) {
    return std::string{"cannot stat: "} + std::strerror(errno);
  }
  if (S_ISDIR(st.st_mode)) {
    return std::string{"is a directory, not a file"};
  }
  if (!S_ISREG(st.st_mode)) {
    return std::string{"is not a regular file (a device, FIFO or socket)"};
  }
  if (static_cast<std::uint64_t>(st.st_size) > max_bytes) {
    return "is " + std::to_string(st.st_size) + " bytes, more than the " + std::to_string(max_bytes) +
           " this reader accepts";
  }
  out.resize(static_cast<std::size_t>(st.st_size));
  std::size_t got = 0;
  while (got < out.size()) {
    const ssize_t n = ::read(fd.get(), out.data() + got, out.size() - got);
    if (n < 0 && errno == EINTR) {
      continue;
    }
    if (n < 0) {
      out.clear();
      return std::string{"read error: "} + std::strerror(errno);
    }
    if (n == 0) {  // the file shrank while we read it
      out.resize(got);
      break;
    }
    got += static_cast<std::size_t>(n);
  }
  return std::nullopt;
}

}  // namespace velest::platform
