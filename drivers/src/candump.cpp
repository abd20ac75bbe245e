#include "velest/drivers/candump.hpp"

#include <algorithm>
#include <cstring>
#include <new>

namespace velest::drivers {
namespace {

constexpr std::int64_t kNsPerSec = 1'000'000'000;
constexpr std::size_t kMaxSecondsDigits = 10;
constexpr std::int64_t kMaxSeconds = 9'000'000'000;  // keeps seconds * 1e9 inside int64 (year 2255)

// The value of each hex digit, -1 for any other character (a lookup, not three range tests per character).
constexpr std::array<std::int8_t, 256> kHexValue = [] {
  std::array<std::int8_t, 256> t{};
  t.fill(-1);
  for (std::size_t c = 0; c < 10; ++c) {
    t['0' + c] = static_cast<std::int8_t>(c);
  }
  for (std::size_t c = 0; c < 6; ++c) {
    t['a' + c] = static_cast<std::int8_t>(10 + c);
    t['A' + c] = static_cast<std::int8_t>(10 + c);
  }
  return t;
}();

int hex_value(char c) noexcept { return kHexValue[static_cast<unsigned char>(c)]; }

bool is_space(char c) noexcept { return c == ' ' || c == '\t'; }

constexpr std::array<char, 16> kHex{'0', '1', '2', '3', '4', '5', '6', '7', '8', '9', 'A', 'B', 'C', 'D', 'E', 'F'};

// The line as candump -L writes it, from its first character: "(" 10 digits "." 6 digits ") " interface
// " " 3 hex digits "#" 0-8 bytes as hex pairs, nothing after. True with `rec` filled where the line has
// exactly that shape and parse_candump_line's general rules accept it (the same values, as a test checks
// over every shape); false otherwise, and the general parser then decides. The fixed widths let the
// digits go without a bounds check or a branch each: replay reads every line of a log through here.
bool parse_canonical_line(std::string_view line, CandumpRecord& rec) noexcept {
  constexpr std::size_t kStamp = 20;  // "(1780308000.004107) "
  const std::size_t n = line.size();
  if (n < kStamp + 2 + 4 || line[0] != '(' || line[11] != '.' || line[18] != ')' || line[19] != ' ') {
    return false;
  }
  unsigned bad = 0;
  std::int64_t sec = 0;
  for (std::size_t k = 1; k <= 10; ++k) {
    const unsigned d = static_cast<unsigned char>(line[k]) - unsigned{'0'};
    bad |= d > 9 ? 1U : 0U;
    sec = sec * 10 + static_cast<std::int64_t>(d);
  }
  std::int64_t micros = 0;
  for (std::size_t k = 12; k <= 17; ++k) {
    const unsigned d = static_cast<unsigned char>(line[k]) - unsigned{'0'};
    bad |= d > 9 ? 1U : 0U;
    micros = micros * 10 + static_cast<std::int64_t>(d);
  }
  if (bad != 0 || sec > kMaxSeconds) {
    return false;
  }
  // the interface: up to the next space, 1 to kIfNameLen - 1 characters
  std::size_t p = kStamp;
  const std::size_t iface_end = std::min(n, kStamp + kIfNameLen);
  while (p < iface_end && line[p] != ' ') {
    if (line[p] == '\t') {
      return false;
    }
    ++p;
  }
  const std::size_t iface_len = p - kStamp;
  if (iface_len == 0 || iface_len >= kIfNameLen || p + 5 > n || line[p] != ' ' || line[p + 4] != '#') {
    return false;
  }
  const int h0 = hex_value(line[p + 1]);
  const int h1 = hex_value(line[p + 2]);
  const int h2 = hex_value(line[p + 3]);
  if ((h0 | h1 | h2) < 0) {
    return false;
  }
  const auto id = static_cast<std::uint32_t>((h0 << 8) | (h1 << 4) | h2);
  p += 5;
  const std::size_t hex = n - p;
  if (id > CanFrame::kSffMask || hex % 2 != 0 || hex > 2 * std::size_t{CanFrame::kMaxLen}) {
    return false;
  }
  int data_bad = 0;
  for (std::size_t b = 0; b < hex / 2; ++b) {
    const int hi = hex_value(line[p + 2 * b]);
    const int lo = hex_value(line[p + 2 * b + 1]);
    data_bad |= hi | lo;
    rec.frame.data[b] = static_cast<std::uint8_t>((hi << 4) | lo);
  }
  if (data_bad < 0) {
    return false;
  }
  std::memcpy(rec.iface.data(), line.data() + kStamp, iface_len);
  rec.frame.id = id;
  rec.frame.len = static_cast<std::uint8_t>(hex / 2);
  rec.timestamp_ns = sec * kNsPerSec + micros * 1'000;
  return true;
}

}  // namespace

std::string_view CandumpRecord::interface() const noexcept {
  std::size_t n = 0;
  while (n < iface.size() && iface[n] != '\0') {
    ++n;
  }
  return {iface.data(), n};
}

const char* to_string(CandumpError e) noexcept {
  switch (e) {
    case CandumpError::kNone:
      return "ok";
    case CandumpError::kEmpty:
      return "empty line";
    case CandumpError::kTooLong:
      return "line too long";
    case CandumpError::kBadTimestamp:
      return "missing or malformed (seconds.fraction) timestamp";
    case CandumpError::kBadInterface:
      return "missing or too long interface name";
    case CandumpError::kBadId:
      return "identifier is not 3 or 8 hex digits";
    case CandumpError::kBadData:
      return "malformed data bytes";
    case CandumpError::kFdUnsupported:
      return "CAN FD frames are not supported";
    case CandumpError::kTrailing:
      return "unexpected characters after the frame";
  }
  return "?";
}

CandumpError parse_candump_line(std::string_view line, CandumpRecord& out) noexcept {
  // candump -L's own lines (all of a log, nearly) by the fixed-width path; the rest, and every error, by
  // the general one
  std::string_view s = line;
  if (!s.empty() && s.back() == '\n') {
    s.remove_suffix(1);
  }
  if (!s.empty() && s.front() == '(' && !is_space(s.back()) && s.back() != '\r' && s.size() <= kCandumpMaxLine) {
    CandumpRecord rec{};
    if (parse_canonical_line(s, rec)) {
      out = rec;
      return CandumpError::kNone;
    }
  }
  return detail::parse_candump_line_general(line, out);
}

CandumpError detail::parse_candump_line_general(std::string_view line, CandumpRecord& out) noexcept {
  while (!line.empty() && (line.back() == '\n' || line.back() == '\r' || is_space(line.back()))) {
    line.remove_suffix(1);
  }
  std::size_t p = 0;
  while (p < line.size() && is_space(line[p])) {
    ++p;
  }
  if (p == line.size()) {
    return CandumpError::kEmpty;
  }
  if (line.size() > kCandumpMaxLine) {
    return CandumpError::kTooLong;
  }
  CandumpRecord rec{};

  // (seconds.fraction)
  if (line[p] != '(') {
    return CandumpError::kBadTimestamp;
  }
  ++p;
  std::int64_t sec = 0;
  std::size_t digits = 0;
  while (p < line.size() && line[p] >= '0' && line[p] <= '9') {
    if (++digits > kMaxSecondsDigits) {
      return CandumpError::kBadTimestamp;
    }
    sec = sec * 10 + (line[p] - '0');
    ++p;
  }
  if (digits == 0 || sec > kMaxSeconds || p >= line.size() || line[p] != '.') {
    return CandumpError::kBadTimestamp;
  }
  ++p;
  std::int64_t frac = 0;
  digits = 0;
  while (p < line.size() && line[p] >= '0' && line[p] <= '9') {
    if (++digits > 9) {
      return CandumpError::kBadTimestamp;
    }
    frac = frac * 10 + (line[p] - '0');
    ++p;
  }
  if (digits == 0 || p >= line.size() || line[p] != ')') {
    return CandumpError::kBadTimestamp;
  }
  ++p;
  // The fraction's digits scaled to nanoseconds by a table, not a division per digit.
  static constexpr std::array<std::int64_t, 10> kNsPerDigitPlace{
      {0, 100'000'000, 10'000'000, 1'000'000, 100'000, 10'000, 1'000, 100, 10, 1}};
  rec.timestamp_ns = sec * kNsPerSec + frac * kNsPerDigitPlace[digits];

  // interface
  if (p >= line.size() || !is_space(line[p])) {
    return CandumpError::kBadInterface;
  }
  while (p < line.size() && is_space(line[p])) {
    ++p;
  }
  std::size_t n = 0;
  while (p < line.size() && !is_space(line[p])) {
    if (n + 1 >= kIfNameLen) {
      return CandumpError::kBadInterface;
    }
    rec.iface[n++] = line[p++];
  }
  if (n == 0) {
    return CandumpError::kBadInterface;
  }
  while (p < line.size() && is_space(line[p])) {
    ++p;
  }

  // ID#
  const std::size_t id_start = p;
  std::uint32_t id = 0;
  while (p < line.size() && line[p] != '#') {
    const int h = hex_value(line[p]);
    if (h < 0 || p - id_start >= 8) {
      return CandumpError::kBadId;
    }
    id = (id << 4U) | static_cast<std::uint32_t>(h);
    ++p;
  }
  const std::size_t id_len = p - id_start;
  if (p >= line.size() || (id_len != 3 && id_len != 8)) {
    return CandumpError::kBadId;
  }
  ++p;  // '#'
  if (id_len == 3) {
    if (id > CanFrame::kSffMask) {
      return CandumpError::kBadId;
    }
  } else if ((id & CanFrame::kErrFlag) != 0) {
    id &= (CanFrame::kErrFlag | CanFrame::kEffMask);  // error frame: 29-bit error class, no EFF flag
  } else {
    if (id > CanFrame::kEffMask) {
      return CandumpError::kBadId;
    }
    id |= CanFrame::kEffFlag;
  }
  rec.frame.id = id;

  if (p < line.size() && line[p] == '#') {
    return CandumpError::kFdUnsupported;
  }
  if (p < line.size() && (line[p] == 'R' || line[p] == 'r')) {
    rec.frame.id |= CanFrame::kRtrFlag;
    ++p;
    if (p < line.size() && line[p] >= '0' && line[p] <= '8') {  // newer can-utils: R<dlc>
      rec.frame.len = static_cast<std::uint8_t>(line[p] - '0');
      ++p;
    }
  } else {
    std::uint8_t len = 0;
    while (p < line.size() && !is_space(line[p])) {
      if (line[p] == '.') {  // optional byte separator
        ++p;
        continue;
      }
      const int hi = hex_value(line[p]);
      const int lo = p + 1 < line.size() ? hex_value(line[p + 1]) : -1;
      if (hi < 0 || lo < 0 || len >= CanFrame::kMaxLen) {
        return CandumpError::kBadData;
      }
      rec.frame.data[len++] = static_cast<std::uint8_t>((hi << 4) | lo);
      p += 2;
    }
    rec.frame.len = len;
  }
  if (p != line.size()) {
    return CandumpError::kTrailing;
  }
  out = rec;
  return CandumpError::kNone;
}

std::size_t format_candump_line(std::int64_t timestamp_ns, std::string_view iface, const CanFrame& frame, char* buf,
                                std::size_t cap) noexcept {
  if (timestamp_ns < 0 || iface.empty() || iface.size() >= kIfNameLen) {
    return 0;
  }
  std::array<char, 64> tmp{};
  std::size_t n = 0;
  const auto put = [&](char c) noexcept { tmp[n++] = c; };
  const auto put_dec = [&](std::int64_t v, int width) noexcept {
    std::array<char, 20> d{};
    int k = 0;
    do {
      d[static_cast<std::size_t>(k++)] = static_cast<char>('0' + v % 10);
      v /= 10;
    } while (v > 0 && k < 20);
    for (int i = k; i < width; ++i) {
      put('0');
    }
    while (k > 0) {
      put(d[static_cast<std::size_t>(--k)]);
    }
  };
  const auto put_hex = [&](std::uint32_t v, int digits) noexcept {
    for (int i = digits - 1; i >= 0; --i) {
      put(kHex[(v >> (4U * static_cast<unsigned>(i))) & 0xFU]);
    }
  };
  put('(');
  put_dec(timestamp_ns / kNsPerSec, 10);
  put('.');
  put_dec((timestamp_ns % kNsPerSec) / 1000, 6);
  put(')');
  put(' ');
  for (const char c : iface) {
    put(c);
  }
  put(' ');
  if (frame.error()) {
    put_hex(frame.id & (CanFrame::kErrFlag | CanFrame::kEffMask), 8);
  } else if (frame.extended()) {
    put_hex(frame.id & CanFrame::kEffMask, 8);
  } else {
    put_hex(frame.id & CanFrame::kSffMask, 3);
  }
  put('#');
  if (frame.remote()) {
    put('R');
    if (frame.len > 0 && frame.len <= CanFrame::kMaxLen) {  // as can-utils: the DLC of a remote frame, if any
      put(static_cast<char>('0' + frame.len));
    }
  } else {
    const std::size_t len = frame.len <= CanFrame::kMaxLen ? frame.len : CanFrame::kMaxLen;
    for (std::size_t i = 0; i < len; ++i) {
      put_hex(frame.data[i], 2);
    }
  }
  put('\n');
  if (n > cap) {
    return 0;
  }
  std::memcpy(buf, tmp.data(), n);
  return n;
}

CandumpReader::~CandumpReader() {
  if (owned_ && f_ != nullptr) {
    std::fclose(f_);
  }
}

bool CandumpReader::open(const char* path) noexcept {
  if (owned_ && f_ != nullptr) {
    std::fclose(f_);
  }
  owned_ = false;
  f_ = nullptr;
  if (std::strcmp(path, "-") == 0) {
    f_ = stdin;
    restart();
    return true;
  }
  f_ = std::fopen(path, "re");
  owned_ = f_ != nullptr;
  restart();
  return f_ != nullptr;
}

void CandumpReader::attach(std::FILE* f) noexcept {
  if (owned_ && f_ != nullptr) {
    std::fclose(f_);
  }
  f_ = f;
  owned_ = false;
  restart();
}

bool CandumpReader::rewind() noexcept {
  if (f_ == nullptr) {
    return false;
  }
  line_ = 0;
  restart();
  return std::fseek(f_, 0, SEEK_SET) == 0;
}

void CandumpReader::restart() noexcept {
  pos_ = 0;
  end_ = 0;
  at_eof_ = false;
}

bool CandumpReader::refill() noexcept {
  if (at_eof_ || f_ == nullptr) {
    return false;
  }
  if (!chunk_) {
    chunk_.reset(new (std::nothrow) char[kChunk]);
    if (!chunk_) {  // not the log's end: said so, not taken for an empty log
      if (sink_ != nullptr) {
        std::fprintf(sink_, "%s: cannot allocate the %zu KiB read buffer\n", name_, kChunk / 1024);
      }
      at_eof_ = true;
      return false;
    }
  }
  if (pos_ > 0) {
    std::memmove(chunk_.get(), chunk_.get() + pos_, end_ - pos_);
    end_ -= pos_;
    pos_ = 0;
  }
  const std::size_t got = fread_unlocked(chunk_.get() + end_, 1, kChunk - end_, f_);  // the reader is the only user
  end_ += got;
  if (got == 0) {
    at_eof_ = true;
  }
  return got > 0;
}

void CandumpReader::note(CandumpError e, std::string_view text) noexcept {
  if (malformed_ < kKeptIssues) {
    issues_[malformed_] = Issue{line_, e};
  }
  ++malformed_;
  ++by_error_[static_cast<std::size_t>(e)];
  if (sink_ != nullptr && malformed_ <= kPrintedIssues) {
    while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) {
      text.remove_suffix(1);
    }
    // A too-long line is shown to 80 characters only (the whole line was never read).
    const int shown = e == CandumpError::kTooLong ? 80 : static_cast<int>(text.size());
    std::fprintf(sink_, "%s:%zu: %s: %.*s%s\n", name_, line_, to_string(e),
                 std::min(shown, static_cast<int>(text.size())), text.data(), e == CandumpError::kTooLong ? "..." : "");
    if (malformed_ == kPrintedIssues) {
      std::fprintf(sink_, "%s: further malformed lines are counted, not shown\n", name_);
    }
  }
}

void CandumpReader::print_summary() const noexcept {
  if (sink_ == nullptr || malformed_ == 0) {
    return;
  }
  std::fprintf(sink_, "%s: %zu malformed line%s skipped (", name_, malformed_, malformed_ == 1 ? "" : "s");
  const char* sep = "";
  for (std::size_t i = 0; i < by_error_.size(); ++i) {
    if (by_error_[i] != 0) {
      std::fprintf(sink_, "%s%zu %s", sep, by_error_[i], to_string(static_cast<CandumpError>(i)));
      sep = ", ";
    }
  }
  std::fprintf(sink_, ")");
  if (malformed_ > kPrintedIssues) {
    std::fprintf(sink_, "; the first %zu shown above, first at line %zu", kPrintedIssues, issues_[0].line);
  }
  std::fprintf(sink_, "\n");
}

bool CandumpReader::next(CandumpRecord& out) noexcept {
  if (f_ == nullptr) {
    return false;
  }
  // Lines as fgets with a kCandumpMaxLine + 2 byte buffer would give them: up to and with their '\n', the
  // last one without it; one longer than kCandumpMaxLine characters is reported by its start and skipped.
  constexpr std::size_t kMaxRead = kCandumpMaxLine + 1;
  for (;;) {
    const char* nl = nullptr;
    while (true) {  // the chunk holds a whole line, or the stream's end, or more than kMaxRead bytes
      const std::size_t have = end_ - pos_;
      nl = have > 0 ? static_cast<const char*>(std::memchr(chunk_.get() + pos_, '\n', have)) : nullptr;
      if (nl != nullptr || have > kMaxRead || !refill()) {
        break;
      }
    }
    const std::size_t have = end_ - pos_;
    if (have == 0) {
      return false;
    }
    const char* start = chunk_.get() + pos_;
    const std::size_t len = nl != nullptr ? static_cast<std::size_t>(nl - start) + 1 : have;
    ++line_;
    if (len > kMaxRead || (len == kMaxRead && nl == nullptr)) {
      // the line does not fit: report its start, skip the rest of it
      note(CandumpError::kTooLong, std::string_view{start, kMaxRead});
      bool found = nl != nullptr;
      pos_ = found ? pos_ + len : end_;
      while (!found && refill()) {
        const auto* p = static_cast<const char*>(std::memchr(chunk_.get() + pos_, '\n', end_ - pos_));
        found = p != nullptr;
        pos_ = found ? static_cast<std::size_t>(p - chunk_.get()) + 1 : end_;
      }
      continue;
    }
    pos_ += len;
    const std::string_view text{start, len};
    const CandumpError e = parse_candump_line(text, out);
    if (e == CandumpError::kNone) {
      ++records_;
      return true;
    }
    if (e != CandumpError::kEmpty) {
      note(e, text);
    }
  }
}

CandumpWriter::~CandumpWriter() { close(); }

bool CandumpWriter::open(const char* path) noexcept {
  close();
  if (std::strcmp(path, "-") == 0) {
    f_ = stdout;
    owned_ = false;
    return true;
  }
  f_ = std::fopen(path, "we");
  owned_ = f_ != nullptr;
  return f_ != nullptr;
}

void CandumpWriter::attach(std::FILE* f) noexcept {
  close();
  f_ = f;
  owned_ = false;
}

bool CandumpWriter::write(std::int64_t timestamp_ns, std::string_view iface, const CanFrame& frame) noexcept {
  std::array<char, 64> line{};
  const std::size_t n = format_candump_line(timestamp_ns, iface, frame, line.data(), line.size());
  if (f_ == nullptr || n == 0 || std::fwrite(line.data(), 1, n, f_) != n) {
    ++failures_;
    return false;
  }
  ++written_;
  return true;
}

bool CandumpWriter::close() noexcept {
  bool ok = failures_ == 0;
  if (f_ != nullptr) {
    if (std::fflush(f_) != 0) {
      ok = false;
    }
    if (owned_ && std::fclose(f_) != 0) {
      ok = false;
    }
  }
  f_ = nullptr;
  owned_ = false;
  return ok;
}

}  // namespace velest::drivers
