#include "velest/drivers/socketcan.hpp"

#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <linux/net_tstamp.h>
#include <net/if.h>
#include <net/if_arp.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>

namespace velest::drivers {
namespace {

constexpr std::int64_t kNsPerSec = 1'000'000'000;

std::int64_t realtime_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * kNsPerSec + ts.tv_nsec;
}

// One cmsg time stamp triple (software, deprecated, raw hardware). The kernel
// writes struct scm_timestamping (native long fields) or, for the _NEW option
// on 32-bit ABIs with 64-bit time, struct scm_timestamping64: tell them apart by size.
bool read_stamps(const cmsghdr* c, std::int64_t& sw_ns, std::int64_t& hw_ns) noexcept {
  const std::size_t payload = c->cmsg_len - CMSG_LEN(0);
  const unsigned char* d = CMSG_DATA(c);
  if (payload >= 6 * sizeof(std::int64_t)) {
    std::array<std::int64_t, 6> v{};
    std::memcpy(v.data(), d, sizeof(v));
    sw_ns = v[0] * kNsPerSec + v[1];
    hw_ns = v[4] * kNsPerSec + v[5];
    return true;
  }
  if (payload >= 6 * sizeof(long)) {
    std::array<long, 6> v{};
    std::memcpy(v.data(), d, sizeof(v));
    sw_ns = static_cast<std::int64_t>(v[0]) * kNsPerSec + v[1];
    hw_ns = static_cast<std::int64_t>(v[4]) * kNsPerSec + v[5];
    return true;
  }
  return false;
}

bool read_timespec(const cmsghdr* c, std::int64_t& ns) noexcept {
  const std::size_t payload = c->cmsg_len - CMSG_LEN(0);
  const unsigned char* d = CMSG_DATA(c);
  if (payload >= 2 * sizeof(std::int64_t)) {
    std::array<std::int64_t, 2> v{};
    std::memcpy(v.data(), d, sizeof(v));
    ns = v[0] * kNsPerSec + v[1];
    return true;
  }
  if (payload >= 2 * sizeof(long)) {
    std::array<long, 2> v{};
    std::memcpy(v.data(), d, sizeof(v));
    ns = static_cast<std::int64_t>(v[0]) * kNsPerSec + v[1];
    return true;
  }
  return false;
}

bool is_timestamping_type(int type) noexcept {
#ifdef SO_TIMESTAMPING_NEW
  if (type == SO_TIMESTAMPING_NEW) {
    return true;
  }
#endif
#ifdef SO_TIMESTAMPING_OLD
  if (type == SO_TIMESTAMPING_OLD) {
    return true;
  }
#endif
  return type == SO_TIMESTAMPING;
}

bool is_timestampns_type(int type) noexcept {
#ifdef SO_TIMESTAMPNS_NEW
  if (type == SO_TIMESTAMPNS_NEW) {
    return true;
  }
#endif
#ifdef SO_TIMESTAMPNS_OLD
  if (type == SO_TIMESTAMPNS_OLD) {
    return true;
  }
#endif
  return type == SO_TIMESTAMPNS;
}

}  // namespace

const char* to_string(TimestampSource s) noexcept {
  switch (s) {
    case TimestampSource::kNone:
      return "none";
    case TimestampSource::kSoftware:
      return "software";
    case TimestampSource::kHardware:
      return "hardware";
    case TimestampSource::kLog:
      return "log";
  }
  return "?";
}

ErrorFrameInfo classify_error_frame(const CanFrame& f) noexcept {
  ErrorFrameInfo e{};
  if (!f.error()) {
    return e;
  }
  const std::uint32_t cls = f.id & CAN_ERR_MASK;
  e.bus_off = (cls & CAN_ERR_BUSOFF) != 0;
  e.restarted = (cls & CAN_ERR_RESTARTED) != 0;
  e.protocol = (cls & (CAN_ERR_PROT | CAN_ERR_BUSERROR)) != 0;
  e.no_ack = (cls & CAN_ERR_ACK) != 0;
  e.tx_timeout = (cls & CAN_ERR_TX_TIMEOUT) != 0;
  e.lost_arbitration = (cls & CAN_ERR_LOSTARB) != 0;
  if ((cls & CAN_ERR_CRTL) != 0 && f.len >= 2) {
    const std::uint8_t c = f.data[1];
    e.error_passive = (c & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0;
    e.error_warning = (c & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) != 0;
    e.rx_overflow = (c & (CAN_ERR_CRTL_RX_OVERFLOW | CAN_ERR_CRTL_TX_OVERFLOW)) != 0;
    e.back_to_active = c == CAN_ERR_CRTL_ACTIVE;
  }
  if (f.len >= 8) {
    e.tx_errors = f.data[6];
    e.rx_errors = f.data[7];
  }
  return e;
}

SocketCan::~SocketCan() { close(); }

void SocketCan::close() noexcept {
  if (fd_ >= 0) {
    ::close(fd_);
  }
  fd_ = -1;
}

CanOpenError SocketCan::fail(CanOpenError e, const char* what, int err) noexcept {
  const std::string_view name = iface();
  switch (e) {
    case CanOpenError::kNoCanSupport:
      std::snprintf(error_.data(), error_.size(), "CAN: %s: %s (kernel without CAN / can-raw module not loaded)", what,
                    std::strerror(err));
      break;
    case CanOpenError::kNoSuchInterface:
      std::snprintf(error_.data(), error_.size(), "CAN interface '%.*s' does not exist", static_cast<int>(name.size()),
                    name.data());
      break;
    case CanOpenError::kNotCan:
      std::snprintf(error_.data(), error_.size(), "interface '%.*s' is not a CAN interface",
                    static_cast<int>(name.size()), name.data());
      break;
    case CanOpenError::kBadName:
      std::snprintf(error_.data(), error_.size(), "CAN interface name '%.*s' is empty or longer than 15 characters",
                    static_cast<int>(name.size()), name.data());
      break;
    default:
      std::snprintf(error_.data(), error_.size(), "CAN interface '%.*s': %s: %s", static_cast<int>(name.size()),
                    name.data(), what, std::strerror(err));
      break;
  }
  close();
  return e;
}

CanOpenError SocketCan::open(const Config& cfg) noexcept {
  close();
  error_[0] = '\0';
  iface_len_ = cfg.iface.size() < iface_.size() ? cfg.iface.size() : iface_.size() - 1;
  std::memcpy(iface_.data(), cfg.iface.data(), iface_len_);
  iface_[iface_len_] = '\0';
  if (cfg.iface.empty() || cfg.iface.size() >= IFNAMSIZ) {
    return fail(CanOpenError::kBadName, "name", EINVAL);
  }
  receive_ = cfg.receive;
  error_frames_ = cfg.error_frames;
  rcvbuf_ = cfg.rcvbuf_bytes;
  sndbuf_ = cfg.sndbuf_bytes;
  id_count_ = 0;
  for (const std::uint32_t id : cfg.rx_ids) {
    if (id_count_ == kMaxFilters) {
      break;
    }
    ids_[id_count_++] = id;
  }
  return reopen();
}

CanOpenError SocketCan::reopen() noexcept {
  close();
  drops_base_ = stats_.rx_kernel_drops;
  fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd_ < 0) {
    return fail(CanOpenError::kNoCanSupport, "socket(PF_CAN, SOCK_RAW, CAN_RAW)", errno);
  }
  ifreq ifr{};
  std::memcpy(ifr.ifr_name, iface_.data(), iface_len_ + 1);
  if (::ioctl(fd_, SIOCGIFINDEX, &ifr) < 0) {
    return fail(errno == ENODEV ? CanOpenError::kNoSuchInterface : CanOpenError::kSystem, "SIOCGIFINDEX", errno);
  }
  const int ifindex = ifr.ifr_ifindex;
  if (::ioctl(fd_, SIOCGIFHWADDR, &ifr) == 0 && ifr.ifr_hwaddr.sa_family != ARPHRD_CAN) {
    return fail(CanOpenError::kNotCan, "SIOCGIFHWADDR", 0);
  }

  // kernel filters: exactly the consumed identifiers, data frames only
  std::array<can_filter, kMaxFilters> filters{};
  std::size_t nf = 0;
  if (receive_) {
    for (std::size_t i = 0; i < id_count_; ++i) {
      const std::uint32_t id = ids_[i];
      if ((id & CAN_EFF_FLAG) != 0) {
        filters[nf++] = can_filter{id & (CAN_EFF_FLAG | CAN_EFF_MASK), CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_EFF_MASK};
      } else {
        filters[nf++] = can_filter{id & CAN_SFF_MASK, CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_SFF_MASK};
      }
    }
  }
  if (!receive_ || nf > 0) {
    // no filters at all (receive_ == false) means: receive nothing
    if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, nf > 0 ? filters.data() : nullptr,
                     static_cast<socklen_t>(nf * sizeof(can_filter))) < 0) {
      return fail(CanOpenError::kSystem, "CAN_RAW_FILTER", errno);
    }
  }
  const can_err_mask_t err_mask = (receive_ && error_frames_) ? CAN_ERR_MASK : 0U;
  if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof(err_mask)) < 0) {
    return fail(CanOpenError::kSystem, "CAN_RAW_ERR_FILTER", errno);
  }
  if (rcvbuf_ > 0 && ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &rcvbuf_, sizeof(rcvbuf_)) < 0) {
    return fail(CanOpenError::kSystem, "SO_RCVBUF", errno);
  }
  if (sndbuf_ > 0 && ::setsockopt(fd_, SOL_SOCKET, SO_SNDBUF, &sndbuf_, sizeof(sndbuf_)) < 0) {
    return fail(CanOpenError::kSystem, "SO_SNDBUF", errno);
  }
  if (receive_) {
    const int ts_flags = SOF_TIMESTAMPING_RX_HARDWARE | SOF_TIMESTAMPING_RAW_HARDWARE | SOF_TIMESTAMPING_RX_SOFTWARE |
                         SOF_TIMESTAMPING_SOFTWARE;
    timestamping_ = ::setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPING, &ts_flags, sizeof(ts_flags)) == 0;
    if (!timestamping_) {
      const int on = 1;
      (void)::setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof(on));
    }
    const int on = 1;
    (void)::setsockopt(fd_, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof(on));  // kernel drop counter per message
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifindex;
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) < 0) {
    return fail(errno == ENODEV ? CanOpenError::kNoSuchInterface : CanOpenError::kSystem, "bind", errno);
  }
  return CanOpenError::kNone;
}

bool SocketCan::interface_up() const noexcept {
  int s = fd_;
  bool own = false;
  if (s < 0) {
    s = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
    own = true;
    if (s < 0) {
      return false;
    }
  }
  ifreq ifr{};
  std::memcpy(ifr.ifr_name, iface_.data(), iface_len_ + 1);
  const bool up =
      ::ioctl(s, SIOCGIFFLAGS, &ifr) == 0 && (ifr.ifr_flags & IFF_UP) != 0 && (ifr.ifr_flags & IFF_RUNNING) != 0;
  if (own) {
    ::close(s);
  }
  return up;
}

int SocketCan::receive(std::span<RxFrame> out, int timeout_ms) noexcept {
  if (fd_ < 0) {
    return -EBADF;
  }
  const std::size_t want = out.size() < kBatch ? out.size() : kBatch;
  if (want == 0) {
    return 0;
  }
  if (timeout_ms != 0) {
    pollfd p{fd_, POLLIN, 0};
    const int pr = ::poll(&p, 1, timeout_ms);
    if (pr < 0) {
      return errno == EINTR ? 0 : -errno;
    }
    if (pr == 0) {
      return 0;
    }
  }
  constexpr std::size_t kCtrl = CMSG_SPACE(6 * sizeof(std::int64_t)) + CMSG_SPACE(sizeof(std::uint32_t)) + 64;
  std::array<can_frame, kBatch> frames{};
  std::array<iovec, kBatch> iov{};
  std::array<mmsghdr, kBatch> msgs{};
  alignas(cmsghdr) std::array<std::array<unsigned char, kCtrl>, kBatch> ctrl{};
  for (std::size_t i = 0; i < want; ++i) {
    iov[i].iov_base = &frames[i];
    iov[i].iov_len = sizeof(can_frame);
    msgs[i].msg_hdr.msg_iov = &iov[i];
    msgs[i].msg_hdr.msg_iovlen = 1;
    msgs[i].msg_hdr.msg_control = ctrl[i].data();
    msgs[i].msg_hdr.msg_controllen = kCtrl;
  }
  const int n = ::recvmmsg(fd_, msgs.data(), static_cast<unsigned>(want), MSG_DONTWAIT, nullptr);
  if (n < 0) {
    return (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) ? 0 : -errno;
  }
  ++stats_.rx_batches;
  std::int64_t now = -1;
  int kept = 0;
  for (int k = 0; k < n; ++k) {
    const auto i = static_cast<std::size_t>(k);
    if (msgs[i].msg_len < sizeof(can_frame)) {
      continue;  // CAN FD or truncated: not ours
    }
    RxFrame& r = out[static_cast<std::size_t>(kept)];
    r.frame.id = frames[i].can_id;
    r.frame.len = frames[i].can_dlc <= CAN_MAX_DLEN ? frames[i].can_dlc : std::uint8_t{CAN_MAX_DLEN};
    std::memcpy(r.frame.data.data(), frames[i].data, CAN_MAX_DLEN);
    r.source = TimestampSource::kNone;
    r.timestamp_ns = 0;
    for (cmsghdr* c = CMSG_FIRSTHDR(&msgs[i].msg_hdr); c != nullptr; c = CMSG_NXTHDR(&msgs[i].msg_hdr, c)) {
      if (c->cmsg_level != SOL_SOCKET) {
        continue;
      }
      std::int64_t sw = 0;
      std::int64_t hw = 0;
      if (is_timestamping_type(c->cmsg_type) && read_stamps(c, sw, hw)) {
        if (hw != 0) {
          r.timestamp_ns = hw;
          r.source = TimestampSource::kHardware;
        } else if (sw != 0) {
          r.timestamp_ns = sw;
          r.source = TimestampSource::kSoftware;
        }
      } else if (is_timestampns_type(c->cmsg_type) && read_timespec(c, sw)) {
        r.timestamp_ns = sw;
        r.source = TimestampSource::kSoftware;
      } else if (c->cmsg_type == SO_RXQ_OVFL && c->cmsg_len >= CMSG_LEN(sizeof(std::uint32_t))) {
        std::uint32_t drops = 0;
        std::memcpy(&drops, CMSG_DATA(c), sizeof(drops));
        // the kernel reports its running total for the socket
        if (drops_base_ + drops > stats_.rx_kernel_drops) {
          stats_.rx_kernel_drops = drops_base_ + drops;
        }
      }
    }
    if (r.source == TimestampSource::kNone) {
      if (now < 0) {
        now = realtime_ns();
      }
      r.timestamp_ns = now;
      ++stats_.rx_no_stamps;
    } else if (r.source == TimestampSource::kHardware) {
      ++stats_.rx_hw_stamps;
    } else {
      ++stats_.rx_sw_stamps;
    }
    ++stats_.rx_frames;
    ++kept;
  }
  return kept;
}

SocketCan::TxTry SocketCan::try_write(const CanFrame& f) noexcept {
  can_frame cf{};
  cf.can_id = f.id;
  cf.can_dlc = f.len <= CAN_MAX_DLEN ? f.len : std::uint8_t{CAN_MAX_DLEN};
  std::memcpy(cf.data, f.data.data(), CAN_MAX_DLEN);
  const ssize_t w = ::send(fd_, &cf, sizeof(cf), MSG_DONTWAIT);
  if (w == static_cast<ssize_t>(sizeof(cf))) {
    ++stats_.tx_frames;
    return TxTry::kSent;
  }
  if (w < 0 && (errno == ENOBUFS || errno == EAGAIN || errno == EWOULDBLOCK)) {
    ++stats_.tx_buffer_full;
    return TxTry::kFull;
  }
  ++stats_.tx_errors;
  return TxTry::kError;
}

std::size_t SocketCan::flush() noexcept {
  while (tx_count_ > 0 && fd_ >= 0) {
    const TxTry t = try_write(tx_queue_[tx_head_]);
    if (t == TxTry::kFull) {
      break;
    }
    if (t == TxTry::kSent) {
      ++stats_.tx_retried;
    } else {
      ++stats_.tx_dropped;  // a hard error: do not retry this one forever
    }
    tx_head_ = (tx_head_ + 1) % kTxQueue;
    --tx_count_;
  }
  return tx_count_;
}

TxResult SocketCan::send(const CanFrame& frame) noexcept {
  if (fd_ < 0) {
    ++stats_.tx_dropped;
    return TxResult::kDown;
  }
  if (tx_count_ > 0) {
    flush();
  }
  if (tx_count_ == 0) {
    const TxTry t = try_write(frame);
    if (t == TxTry::kSent) {
      return TxResult::kSent;
    }
    if (t == TxTry::kError) {
      ++stats_.tx_dropped;
      return (errno == ENETDOWN || errno == ENODEV || errno == ENXIO) ? TxResult::kDown : TxResult::kDropped;
    }
  }
  if (tx_count_ == kTxQueue) {
    ++stats_.tx_dropped;
    return TxResult::kDropped;
  }
  tx_queue_[(tx_head_ + tx_count_) % kTxQueue] = frame;
  ++tx_count_;
  return TxResult::kQueued;
}

}  // namespace velest::drivers
