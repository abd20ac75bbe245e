#pragma once
/// @file
/// can-utils log files, the `candump -L` format that `canplayer` plays:
///
///     (1436509052.249713) can0 123#DEADBEEF
///     (1436509052.250001) can0 12345678#0011      29-bit identifier (8 hex digits)
///     (1436509052.250100) can0 321#R              remote frame
///
/// The line parser and formatter are heap-free and noexcept (the fuzz target
/// drives the parser). CandumpReader skips malformed lines, counting them and
/// keeping their line numbers; it never stops a replay for one bad line.
/// CAN FD lines (`123##...`) are reported as unsupported.

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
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

[[nodiscard]] const char* to_string(CandumpError e) noexcept;

/// Parses one line (a trailing "\n" or "\r\n" is allowed). `out` is written only on kNone.
[[nodiscard]] CandumpError parse_candump_line(std::string_view line, CandumpRecord& out) noexcept;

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

  CandumpReader() = default;
  ~CandumpReader();
  CandumpReader(const CandumpReader&) = delete;
  CandumpReader& operator=(const CandumpReader&) = delete;

  /// Opens `path` ("-" for stdin). False if it cannot be opened (errno is kept).
  [[nodiscard]] bool open(const char* path) noexcept;
  /// Reads from an already open stream (not closed by the reader).
  void attach(std::FILE* f) noexcept;
  /// Prints every malformed line to `sink` as "<name>:<line>: <reason>: <text>" (nullptr: silent).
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
  /// Re-reads from the start (for looping replays); counters keep running.
  bool rewind() noexcept;

 private:
  void note(CandumpError e, std::string_view text) noexcept;
  std::FILE* f_{};
  bool owned_{};
  std::FILE* sink_{};
  const char* name_{"candump"};
  std::size_t line_{};
  std::size_t records_{};
  std::size_t malformed_{};
  std::array<Issue, kKeptIssues> issues_{};
  std::array<char, kCandumpMaxLine + 2> buf_{};
};

/// A log consumed in time order by a loop whose clock advances in steps (a
/// replay, the feature extraction, the evaluation runner): each feed_until(t)
/// hands every record stamped at or before t to `sink`, once.
class CandumpCursor {
 public:
  /// Reads the first record; `reader` must outlive the cursor.
  explicit CandumpCursor(CandumpReader& reader) noexcept : reader_{&reader} { have_ = reader.next(rec_); }

  /// False once every record was fed (or the log had none).
  [[nodiscard]] bool has_next() const noexcept { return have_; }
  /// Time stamp of the next record (only while has_next()).
  [[nodiscard]] std::int64_t next_timestamp_ns() const noexcept { return rec_.timestamp_ns; }

  template <class Sink>
  void feed_until(std::int64_t t_ns, Sink&& sink) noexcept {
    while (have_ && rec_.timestamp_ns <= t_ns) {
      sink(static_cast<const CandumpRecord&>(rec_));
      have_ = reader_->next(rec_);
    }
  }

 private:
  CandumpReader* reader_;
  CandumpRecord rec_{};
  bool have_{};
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
