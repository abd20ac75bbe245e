#pragma once
/// @file
/// Linux SocketCAN (CAN_RAW) for velest: one socket per direction.
///
///     SocketCan rx;
///     SocketCan::Config cfg{.iface = "can0", .rx_ids = ids};        // kernel filters for the consumed IDs
///     if (rx.open(cfg) != CanOpenError::kNone) fprintf(stderr, "%s\n", rx.error_text());
///     std::array<RxFrame, 32> batch;
///     int n = rx.receive(batch, 100);     // poll + recvmmsg: n frames, 0 on timeout, -errno on error
///
/// Receive time stamps come from SO_TIMESTAMPING: the hardware stamp when the
/// interface provides one, else the kernel's software stamp (both CLOCK_REALTIME);
/// SO_TIMESTAMPNS where SO_TIMESTAMPING is unavailable. Error frames (bus-off,
/// error-passive/warning, restarted, protocol errors) are delivered as frames
/// with CanFrame::kErrFlag; classify_error_frame() reads them.
/// Transmission never blocks: a frame the kernel refuses with ENOBUFS/EAGAIN
/// (queue or socket buffer full) is counted and kept in a small queue that
/// flush() (and the next send()) retry.
/// open()/close() are start-up / recovery calls (system calls, no allocation);
/// receive(), send() and flush() are the cyclic-path calls.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "velest/drivers/can_frame.hpp"
#include "velest/platform/realtime.hpp"

namespace velest::drivers {

enum class TimestampSource : std::uint8_t {
  kNone,      ///< the kernel gave no stamp: user-space receive time
  kSoftware,  ///< kernel software receive stamp
  kHardware,  ///< the controller's hardware stamp
  kLog,       ///< from a candump log (replay)
};
[[nodiscard]] const char* to_string(TimestampSource s) noexcept;

struct RxFrame {
  std::int64_t timestamp_ns{};  ///< CLOCK_REALTIME (see TimestampSource)
  TimestampSource source{TimestampSource::kNone};
  CanFrame frame{};
};

enum class CanOpenError : std::uint8_t {
  kNone,
  kNoCanSupport,     ///< socket(AF_CAN) failed: the kernel has no CAN (EAFNOSUPPORT) or can-raw is not loaded
  kNoSuchInterface,  ///< no network interface of that name
  kNotCan,           ///< the interface exists but is not a CAN interface
  kBadName,          ///< empty or longer than 15 characters
  kSystem,           ///< another system call failed (errno in error_text())
};

/// What an error frame says about the controller and the bus.
struct ErrorFrameInfo {
  bool bus_off{};         ///< CAN_ERR_BUSOFF
  bool error_passive{};   ///< controller RX or TX error-passive
  bool error_warning{};   ///< controller RX or TX error counter above the warning level
  bool back_to_active{};  ///< controller back to error-active (CAN_ERR_CRTL_ACTIVE)
  bool restarted{};       ///< controller restarted after bus-off (CAN_ERR_RESTARTED)
  bool rx_overflow{};     ///< controller RX buffer overflow
  bool protocol{};        ///< protocol violation / bus error (CAN_ERR_PROT, CAN_ERR_BUSERROR)
  bool no_ack{};          ///< no acknowledgement on transmission (CAN_ERR_ACK)
  bool tx_timeout{};      ///< CAN_ERR_TX_TIMEOUT
  bool lost_arbitration{};
  std::uint8_t tx_errors{};  ///< TX error counter (data[6]) where the driver reports it
  std::uint8_t rx_errors{};  ///< RX error counter (data[7])
};
/// Decodes a SocketCAN error frame (frame.error() must be true; else all false).
VELEST_RT [[nodiscard]] ErrorFrameInfo classify_error_frame(const CanFrame& frame) noexcept;

enum class TxResult : std::uint8_t {
  kSent,     ///< handed to the kernel
  kQueued,   ///< kernel buffer full (ENOBUFS/EAGAIN): kept for a later retry
  kDropped,  ///< the retry queue is full too: frame lost (counted)
  kDown,     ///< socket not open / interface down: frame lost (counted)
};

struct SocketCanStats {
  std::uint64_t rx_frames{};
  std::uint64_t rx_batches{};
  std::uint64_t rx_kernel_drops{};  ///< frames the kernel dropped for a full socket buffer (SO_RXQ_OVFL)
  std::uint64_t rx_hw_stamps{};
  std::uint64_t rx_sw_stamps{};
  std::uint64_t rx_no_stamps{};
  std::uint64_t tx_frames{};
  std::uint64_t tx_buffer_full{};  ///< ENOBUFS/EAGAIN answers (each one counted)
  std::uint64_t tx_retried{};      ///< queued frames sent later
  std::uint64_t tx_dropped{};      ///< lost: retry queue full or interface down
  std::uint64_t tx_errors{};       ///< other send errors
};

class SocketCan {
 public:
  static constexpr std::size_t kMaxFilters = 64;
  static constexpr std::size_t kBatch = 32;    ///< frames per recvmmsg call at most
  static constexpr std::size_t kTxQueue = 64;  ///< frames kept for retry after ENOBUFS

  struct Config {
    std::string_view iface;
    std::span<const std::uint32_t> rx_ids{};  ///< identifiers to receive (CanFrame::id form); empty: all
    bool receive{true};                       ///< false: a transmit-only socket (receives nothing)
    bool error_frames{true};                  ///< subscribe to error frames (bus-off, error-passive, restarted ...)
    int rcvbuf_bytes{0};                      ///< SO_RCVBUF, 0: the system default
    int sndbuf_bytes{0};                      ///< SO_SNDBUF, 0: the system default
  };

  SocketCan() noexcept = default;
  ~SocketCan();
  SocketCan(const SocketCan&) = delete;
  SocketCan& operator=(const SocketCan&) = delete;

  /// Opens and binds a non-blocking CAN_RAW socket on cfg.iface (closing any previous one).
  [[nodiscard]] CanOpenError open(const Config& cfg) noexcept;
  /// Closes and opens again with the same configuration (after an outage).
  [[nodiscard]] CanOpenError reopen() noexcept;
  void close() noexcept;
  [[nodiscard]] bool is_open() const noexcept { return fd_ >= 0; }
  [[nodiscard]] int fd() const noexcept { return fd_; }
  /// A one-line, human-readable reason for the last open() failure.
  [[nodiscard]] const char* error_text() const noexcept { return error_.data(); }
  [[nodiscard]] std::string_view iface() const noexcept { return {iface_.data(), iface_len_}; }

  /// Waits up to timeout_ms (0: do not wait) for frames, then reads up to
  /// min(out.size(), kBatch) of them in one recvmmsg. Returns the count, 0 on
  /// timeout, or -errno (-ENETDOWN: interface went down, -ENODEV: it vanished).
  VELEST_RT [[nodiscard]] int receive(std::span<RxFrame> out, int timeout_ms) noexcept;

  /// Sends without blocking (queued frames go first, keeping the order).
  VELEST_RT TxResult send(const CanFrame& frame) noexcept;
  /// Retries queued frames; returns how many are still queued.
  VELEST_RT std::size_t flush() noexcept;
  [[nodiscard]] std::size_t tx_pending() const noexcept { return tx_count_; }

  /// True when the interface exists and is administratively and operationally up.
  [[nodiscard]] bool interface_up() const noexcept;
  [[nodiscard]] bool timestamping() const noexcept { return timestamping_; }
  [[nodiscard]] const SocketCanStats& stats() const noexcept { return stats_; }

 private:
  enum class TxTry : std::uint8_t { kSent, kFull, kError };
  TxTry try_write(const CanFrame& f) noexcept;
  CanOpenError fail(CanOpenError e, const char* what, int err) noexcept;

  int fd_{-1};
  bool timestamping_{false};
  bool receive_{true};
  bool error_frames_{true};
  int rcvbuf_{0};
  int sndbuf_{0};
  std::array<char, 16> iface_{};
  std::size_t iface_len_{0};
  std::array<std::uint32_t, kMaxFilters> ids_{};
  std::size_t id_count_{0};
  std::array<char, 160> error_{};
  SocketCanStats stats_{};
  std::uint64_t drops_base_{0};  // kernel drop totals of earlier sockets (the kernel counts per socket)
  std::array<CanFrame, kTxQueue> tx_queue_{};
  std::size_t tx_head_{0};
  std::size_t tx_count_{0};
};

}  // namespace velest::drivers
