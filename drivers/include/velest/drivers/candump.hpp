#pragma once
/// @file
/// can-utils log files, the `candump -L` format that `canplayer` plays:
///
///     (1436509052.249713) can0 123#DEADBEEF
///     (1436509052.250001) can0 12345678#0011      29-bit identifier (8 hex digits)
///     (1436509052.250100) can0 321#R              remote frame
///
/// The line parser and formatter are heap-free and noexcept (the fuzz target
/// drives the parser). CandumpReader skips malformed lines, counting them (per
/// reason) and keeping their line numbers; it prints the first
/// kPrintedIssues and a summary, and never stops a replay for one bad line.
/// CAN FD lines (`123##...`) are reported as unsupported.

#include <array>
#include <climits>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string_view>

#include "velest/drivers/can_frame.hpp"

namespace velest::drivers {

inline constexpr std::size_t kIfNameLen = 16;  ///< IFNAMSIZ, the terminating NUL included
inline constexpr std::size_t kCandumpMaxLine = 200;

struct CandumpRecord {
  std::int64_t timestamp_ns{};  ///< the log's time stamp (seconds since the epoch, microsecond resolution)
  std::array<char, kIfNameLen> iface{};
  CanFrame frame{};
  [[nodiscard]] std::string_view interface() const noexcept;
};

enum class CandumpError : std::uint8_t {
  kNone,
  kEmpty,          ///< blank line (skipped, not counted as malformed)
  kTooLong,        ///< longer than kCandumpMaxLine
  kBadTimestamp,   ///< missing or malformed "(seconds.fraction)"
  kBadInterface,   ///< missing interface name or longer than 15 characters
  kBadId,          ///< identifier not 3 or 8 hex digits, or out of range
  kBadData,        ///< odd number of hex digits, a non-hex character, or more than 8 bytes
  kFdUnsupported,  ///< CAN FD frame ("##")
  kTrailing,       ///< unexpected characters after the frame
};
inline constexpr std::size_t kCandumpErrorCount = 9;
static_assert(static_cast<std::size_t>(CandumpError::kTrailing) + 1 == kCandumpErrorCount);

[[nodiscard]] const char* to_string(CandumpError e) noexcept;

/// Parses one line (a trailing "\n" or "\r\n" is allowed). `out` is written only on kNone.
/// candump -L's own shape ("(" 10 digits "." 6 digits ") " interface " " 3 hex digits "#" hex pairs)
/// goes by a fixed-width path, every other line by detail::parse_candump_line_general; both give the
/// same result (CandumpParse.TheFixedWidthPathAgreesWithTheGeneralParser).
[[nodiscard]] CandumpError parse_candump_line(std::string_view line, CandumpRecord& out) noexcept;

namespace detail {
/// The general parser alone (any spacing, 8-digit IDs, RTR, byte separators, every error).
[[nodiscard]] CandumpError parse_candump_line_general(std::string_view line, CandumpRecord& out) noexcept;
}  // namespace detail

/// Formats "(seconds.micros) iface ID#DATA" plus '\n' into `buf`. Returns the
/// number of characters written (no NUL), or 0 when `cap` is too small or the
/// timestamp is negative. 64 bytes always suffice for an interface of up to 15 characters.
[[nodiscard]] std::size_t format_candump_line(std::int64_t timestamp_ns, std::string_view iface, const CanFrame& frame,
                                              char* buf, std::size_t cap) noexcept;

/// Reads a candump -L file line by line (fixed buffer, no allocation after open()).
class CandumpReader {
 public:
  struct Issue {
    std::size_t line{};
    CandumpError error{};
  };
  static constexpr std::size_t kKeptIssues = 16;
  /// Malformed lines printed to the report sink; the rest are counted (see print_summary()).
  static constexpr std::size_t kPrintedIssues = 5;

  CandumpReader() = default;
  ~CandumpReader();
  CandumpReader(const CandumpReader&) = delete;
  CandumpReader& operator=(const CandumpReader&) = delete;

  /// Opens `path` ("-" for stdin). False if it cannot be opened (errno is kept).
  [[nodiscard]] bool open(const char* path) noexcept;
  /// Reads from an already open stream (not closed by the reader).
  void attach(std::FILE* f) noexcept;
  /// Prints the first kPrintedIssues malformed lines to `sink` as "<name>:<line>: <reason>: <text>"
  /// (nullptr: silent), and print_summary() the count of all of them.
  void report_to(std::FILE* sink, const char* name) noexcept {
    sink_ = sink;
    name_ = name;
  }

  /// Next valid record; malformed lines are skipped and counted. False at the end of the file.
  [[nodiscard]] bool next(CandumpRecord& out) noexcept;

  [[nodiscard]] std::size_t line_number() const noexcept { return line_; }
  [[nodiscard]] std::size_t records() const noexcept { return records_; }
  [[nodiscard]] std::size_t malformed() const noexcept { return malformed_; }
  /// The first kKeptIssues malformed lines.
  [[nodiscard]] const std::array<Issue, kKeptIssues>& issues() const noexcept { return issues_; }
  [[nodiscard]] std::size_t issue_count() const noexcept { return malformed_ < kKeptIssues ? malformed_ : kKeptIssues; }
  /// Malformed lines of one reason.
  [[nodiscard]] std::size_t malformed(CandumpError e) const noexcept { return by_error_[static_cast<std::size_t>(e)]; }
  /// To the report sink, if any malformed lines: "<name>: <n> malformed lines skipped (<n> <reason>, ...)",
  /// and how many of them were not printed.
  void print_summary() const noexcept;
  /// Re-reads from the start (for looping replays); counters keep running.
  bool rewind() noexcept;

 private:
  void note(CandumpError e, std::string_view text) noexcept;
  /// Drops the chunk's contents (a new stream, or the same one from its start).
  void restart() noexcept;
  /// The chunk refilled from the stream after what is left unread; false at its end (or on an error).
  [[nodiscard]] bool refill() noexcept;
  /// Bytes read from the stream at a time. The reader splits lines in its own chunk (memchr, no copy
  /// per line), as fgets would with a kCandumpMaxLine + 2 byte buffer.
  static constexpr std::size_t kChunk = std::size_t{1} << 18U;
  std::FILE* f_{};
  bool owned_{};
  std::FILE* sink_{};
  const char* name_{"candump"};
  std::size_t line_{};
  std::size_t records_{};
  std::size_t malformed_{};
  std::array<Issue, kKeptIssues> issues_{};
  std::array<std::size_t, kCandumpErrorCount> by_error_{};
  std::unique_ptr<char[]> chunk_;  // kChunk bytes, allocated by the first read
  std::size_t pos_{};              // the chunk's first unread byte
  std::size_t end_{};              // one past its last valid byte
  bool at_eof_{};                  // the stream has nothing more
};

/// A log consumed in time order by a loop whose clock advances in steps (a
/// replay, the feature extraction, the evaluation runner): each feed_until(t)
/// hands every record stamped at or before t to `sink`, once.
///
/// Time stamps that go backwards are counted (out_of_order()), with the line
/// and the size of the first step back. A record stamped at or before the t of
/// an earlier feed_until() (its cycle has run: it can only be fed late, with a
/// stamp older than what the cycle saw) is not fed but dropped and counted
/// (dropped_late()). With a jump limit set, a record stamped more than the
/// limit before the record fed before it is a jump back of the log's clock,
/// not a late frame: feed_until() stops in front of it, and the loop re-bases
/// its clock on it and calls restart_time() (app/log_time.hpp).
class CandumpCursor {
 public:
  /// Reads the first record; `reader` must outlive the cursor.
  explicit CandumpCursor(CandumpReader& reader) noexcept : reader_{&reader} { advance(); }

  /// False once every record was fed (or the log had none).
  [[nodiscard]] bool has_next() const noexcept { return have_; }
  /// Time stamp of the next record (only while has_next()).
  [[nodiscard]] std::int64_t next_timestamp_ns() const noexcept { return rec_.timestamp_ns; }
  /// Line number of the next record (only while has_next()).
  [[nodiscard]] std::size_t next_line() const noexcept { return rec_line_; }

  /// Stamps this far (ns) behind the record before are jumps, not late frames; <= 0: none are.
  void set_jump_limit(std::int64_t limit_ns) noexcept { jump_limit_ = limit_ns; }

  template <class Sink>
  void feed_until(std::int64_t t_ns, Sink&& sink) noexcept {
    while (have_ && rec_.timestamp_ns <= t_ns) {
      if (jump_limit_ > 0 && last_stamp_ != kNoTime && last_stamp_ - rec_.timestamp_ns > jump_limit_) {
        break;  // a jump back: the loop decides
      }
      if (rec_.timestamp_ns < last_stamp_) {
        note_out_of_order();
      }
      last_stamp_ = rec_.timestamp_ns;
      if (rec_.timestamp_ns <= fed_until_) {
        ++dropped_late_;
      } else {
        sink(static_cast<const CandumpRecord&>(rec_));
      }
      advance();
    }
    fed_until_ = t_ns;
  }

  /// Forgets the previous feeds' instants (the loop's clock was re-based).
  void restart_time() noexcept {
    fed_until_ = kNoTime;
    last_stamp_ = kNoTime;
  }

  /// Records stamped before the record preceding them in the file.
  [[nodiscard]] std::size_t out_of_order() const noexcept { return out_of_order_; }
  /// Of those, the ones stamped at or before an instant already fed: dropped.
  [[nodiscard]] std::size_t dropped_late() const noexcept { return dropped_late_; }
  /// The first out-of-order record: its line and how far (ns) before its predecessor it is stamped.
  [[nodiscard]] std::size_t first_out_of_order_line() const noexcept { return first_back_line_; }
  [[nodiscard]] std::int64_t first_out_of_order_step_ns() const noexcept { return first_back_ns_; }

 private:
  static constexpr std::int64_t kNoTime = INT64_MIN;
  void advance() noexcept {
    have_ = reader_->next(rec_);
    rec_line_ = reader_->line_number();
  }
  void note_out_of_order() noexcept {
    if (out_of_order_++ == 0) {
      first_back_line_ = rec_line_;
      first_back_ns_ = last_stamp_ - rec_.timestamp_ns;
    }
  }

  CandumpReader* reader_;
  CandumpRecord rec_{};
  bool have_{};
  std::size_t rec_line_{};
  std::int64_t jump_limit_{0};
  std::int64_t fed_until_{kNoTime};
  std::int64_t last_stamp_{kNoTime};
  std::size_t out_of_order_{};
  std::size_t dropped_late_{};
  std::size_t first_back_line_{};
  std::int64_t first_back_ns_{};
};

/// Writes a candump -L file that canplayer and candump's tools read.
class CandumpWriter {
 public:
  CandumpWriter() = default;
  ~CandumpWriter();
  CandumpWriter(const CandumpWriter&) = delete;
  CandumpWriter& operator=(const CandumpWriter&) = delete;

  /// Creates/truncates `path` ("-" for stdout). False if it cannot be opened.
  [[nodiscard]] bool open(const char* path) noexcept;
  void attach(std::FILE* f) noexcept;
  /// One line; false on a write error or a negative timestamp (counted in failures()).
  bool write(std::int64_t timestamp_ns, std::string_view iface, const CanFrame& frame) noexcept;
  /// Flushes and closes (also done by the destructor). False if any write failed.
  bool close() noexcept;

  [[nodiscard]] std::size_t written() const noexcept { return written_; }
  [[nodiscard]] std::size_t failures() const noexcept { return failures_; }

 private:
  std::FILE* f_{};
  bool owned_{};
  std::size_t written_{};
  std::size_t failures_{};
};

}  // namespace velest::drivers
