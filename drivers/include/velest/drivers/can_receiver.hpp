#pragma once
/// @file
/// The receive side: frames from the bus (CanReceiver, its own thread) or from
/// a candump log (ReplaySource, simulated time) go through the same RxPipeline
/// (decode, bus-state tracking) into the same SPSC ring of RxSample, so the
/// consumer cannot tell a replay from the bus.
///
///     SpscRing<RxSample, 1024> ring;
///     CanReceiver rx{ring};
///     if (rx.start({.iface = "can0"}) != CanOpenError::kNone) { fprintf(stderr, "%s\n", rx.error_text()); ... }
///     // 200 Hz loop:  RxSample s; while (ring.try_pop(s)) { ... }
///     rx.counters().ring_overflows;   // any thread, any time

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <span>
#include <string_view>
#include <thread>

#include "velest/drivers/candump.hpp"
#include "velest/drivers/codec.hpp"
#include "velest/drivers/socketcan.hpp"
#include "velest/drivers/spsc_ring.hpp"
#include "velest/platform/realtime.hpp"

namespace velest::drivers {

enum class BusState : std::uint8_t {
  kUnknown,
  kActive,   ///< error-active (normal), also after a restart
  kWarning,  ///< an error counter passed the warning level
  kPassive,  ///< error-passive
  kBusOff,   ///< the controller left the bus
  kDown,     ///< the interface is down or gone; the receiver is trying to reopen it
};
[[nodiscard]] const char* to_string(BusState s) noexcept;

enum class RxKind : std::uint8_t {
  kMessage,   ///< `message` holds a decoded sample
  kBusState,  ///< `bus_state` changed
};

/// One element of the receive ring.
struct RxSample {
  std::int64_t timestamp_ns{};  ///< kernel receive stamp (CLOCK_REALTIME) or the log's time stamp
  TimestampSource source{TimestampSource::kNone};
  RxKind kind{RxKind::kMessage};
  BusState bus_state{BusState::kUnknown};
  std::uint8_t counter{};  ///< the frame's alive counter
  Message message{};
};

/// Totals since start; a consistent-enough snapshot readable from any thread.
struct RxCounters {
  std::uint64_t frames{};         ///< data and error frames received
  std::uint64_t decoded{};        ///< frames decoded into samples
  std::uint64_t decode_errors{};  ///< frames rejected by the decoder (unknown ID included)
  std::uint64_t unknown_id{};
  std::uint64_t error_frames{};
  std::uint64_t bus_off{};        ///< bus-off events
  std::uint64_t error_passive{};  ///< error-passive events
  std::uint64_t error_warning{};
  std::uint64_t restarts{};        ///< controller restarts after bus-off
  std::uint64_t outages{};         ///< times the interface went down or vanished
  std::uint64_t reopens{};         ///< successful reopens after an outage
  std::uint64_t kernel_drops{};    ///< frames the kernel dropped (socket buffer full)
  std::uint64_t ring_overflows{};  ///< samples dropped because the ring was full
  std::uint64_t hw_stamps{};
  std::uint64_t sw_stamps{};
  BusState state{BusState::kUnknown};
};

/// Decode + bus state + push. Used by one producer thread.
class RxPipeline {
 public:
  explicit RxPipeline(SpscRingRef<RxSample>& ring, const CanLayout& layout = default_layout()) noexcept
      : ring_{&ring}, decoder_{layout} {}

  /// Decodes one frame and pushes the result (or a bus-state change); false if the ring was full.
  VELEST_RT bool handle(const RxFrame& f) noexcept;
  /// Records a bus-state change (and pushes it); no-op if unchanged.
  VELEST_RT bool set_state(BusState s, std::int64_t timestamp_ns, TimestampSource src) noexcept;
  /// Publishes the totals for counters() (call after each batch).
  VELEST_RT void publish(const SocketCanStats* sock) noexcept;
  [[nodiscard]] RxCounters counters() const noexcept;

  Decoder& decoder() noexcept { return decoder_; }
  SpscRingRef<RxSample>& ring() noexcept { return *ring_; }
  void count_outage() noexcept { ++outages_; }
  void count_reopen() noexcept { ++reopens_; }

 private:
  SpscRingRef<RxSample>* ring_;
  Decoder decoder_;
  BusState state_{BusState::kUnknown};
  std::uint64_t frames_{}, error_frames_{}, bus_off_{}, passive_{}, warning_{}, restarts_{}, outages_{}, reopens_{};
  // published copies (single writer: the producer thread)
  struct Published {
    std::atomic<std::uint64_t> frames{}, decoded{}, decode_errors{}, unknown_id{}, error_frames{}, bus_off{}, passive{},
        warning{}, restarts{}, outages{}, reopens{}, kernel_drops{}, hw{}, sw{};
    std::atomic<BusState> state{BusState::kUnknown};
  };
  Published pub_;
};

/// The bus receiver: a CAN_RAW socket read in batches by its own thread.
class CanReceiver {
 public:
  struct Options {
    std::string_view iface;
    std::span<const std::uint32_t> ids{};  ///< empty: every ID of the layout that velest does not send itself
    int rcvbuf_bytes{0};                   ///< SO_RCVBUF, 0: system default
    int rt_priority{0};                    ///< > 0: SCHED_FIFO priority of the RX thread (best effort)
    int rt_priority_fallback{0};           ///< > 0: tried when rt_priority is refused (e.g. RLIMIT_RTPRIO)
    int reopen_interval_ms{100};           ///< how often an outage checks for the interface
  };

  explicit CanReceiver(SpscRingRef<RxSample>& ring, const CanLayout& layout = default_layout()) noexcept;
  ~CanReceiver();
  CanReceiver(const CanReceiver&) = delete;
  CanReceiver& operator=(const CanReceiver&) = delete;

  /// Opens the interface (a missing interface fails here, with error_text()) and starts the thread.
  [[nodiscard]] CanOpenError start(const Options& opt);
  void stop();
  [[nodiscard]] bool running() const noexcept { return thread_.joinable(); }
  /// Why start() failed (read it only after a failed start()).
  [[nodiscard]] const char* error_text() const noexcept { return sock_.error_text(); }
  [[nodiscard]] RxCounters counters() const noexcept;
  /// The SCHED_FIFO priority the RX thread got (0: none, it runs SCHED_OTHER).
  [[nodiscard]] int rt_priority() const noexcept { return rt_priority_; }
  /// Whether the kernel gives receive time stamps through SO_TIMESTAMPING on this socket.
  [[nodiscard]] bool timestamping() const noexcept { return timestamping_.load(std::memory_order_relaxed); }

 private:
  void run() noexcept;
  const CanLayout* layout_;
  RxPipeline pipe_;
  SocketCan sock_;
  Options opt_{};
  std::array<std::uint32_t, SocketCan::kMaxFilters> ids_{};
  std::size_t id_count_{};
  std::atomic<bool> stop_{false};
  std::thread thread_;
  std::atomic<bool> timestamping_{false};
  int rt_priority_{0};
};

/// Replays a candump log into the ring with simulated time: pump_until(t) pushes
/// every frame logged up to t after the log's first frame. Never drops: when the
/// ring is full it stops and resumes on the next call.
class ReplaySource {
 public:
  explicit ReplaySource(SpscRingRef<RxSample>& ring, const CanLayout& layout = default_layout()) noexcept
      : pipe_{ring, layout} {}

  /// Opens the log; malformed lines are reported to `report` (nullptr: silent) and skipped.
  [[nodiscard]] bool open(const char* path, std::FILE* report = stderr) noexcept;
  /// Only frames logged on `iface` (empty: all).
  void only_interface(std::string_view iface) noexcept;

  /// Pushes the frames with log time <= first + sim_time_ns. Returns how many were pushed.
  /// Reads the log file: meant for replay runs, not for the car.
  std::size_t pump_until(std::int64_t sim_time_ns) noexcept;
  /// True when the whole log has been pushed.
  [[nodiscard]] bool finished() const noexcept { return eof_ && !have_pending_; }
  /// Log time of the first frame (valid after the first pump), and the simulated time reached.
  [[nodiscard]] std::int64_t first_timestamp_ns() const noexcept { return first_ns_; }
  [[nodiscard]] std::int64_t sim_time_ns() const noexcept { return sim_ns_; }
  [[nodiscard]] RxCounters counters() const noexcept { return pipe_.counters(); }
  [[nodiscard]] const CandumpReader& reader() const noexcept { return reader_; }
  RxPipeline& pipeline() noexcept { return pipe_; }

 private:
  bool fetch() noexcept;
  RxPipeline pipe_;
  CandumpReader reader_;
  std::array<char, kIfNameLen> iface_{};
  CandumpRecord pending_{};
  bool have_pending_{false};
  bool eof_{false};
  bool started_{false};
  std::int64_t first_ns_{0};
  std::int64_t sim_ns_{0};
};

}  // namespace velest::drivers
