// candump -L log format: parsing every frame form, rejecting malformed lines
// with their line numbers, writing lines that parse back identically.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <string>
#include <vector>

#include "velest/drivers/candump.hpp"
#include "velest/drivers/codec.hpp"
#include "velest/platform/alloc_counter.hpp"

using namespace velest::drivers;

namespace {
CandumpRecord parse_ok(std::string_view line) {
  CandumpRecord r;
  const CandumpError e = parse_candump_line(line, r);
  EXPECT_EQ(e, CandumpError::kNone) << to_string(e) << ": " << line;
  return r;
}
CandumpError parse_err(std::string_view line) {
  CandumpRecord r;
  return parse_candump_line(line, r);
}
}  // namespace

TEST(CandumpParse, StandardFrame) {
  const CandumpRecord r = parse_ok("(1436509052.249713) can0 123#DEADBEEF\n");
  EXPECT_EQ(r.timestamp_ns, 1436509052249713000LL);
  EXPECT_EQ(r.interface(), "can0");
  EXPECT_EQ(r.frame.id, 0x123U);
  EXPECT_EQ(r.frame.len, 4);
  EXPECT_EQ(r.frame.data[0], 0xDE);
  EXPECT_EQ(r.frame.data[3], 0xEF);
  EXPECT_EQ(r.frame.data[4], 0);
}

TEST(CandumpParse, OtherForms) {
  CandumpRecord r = parse_ok("(0.5) vcan1 12345678#0011\r\n");
  EXPECT_EQ(r.timestamp_ns, 500000000LL);
  EXPECT_TRUE(r.frame.extended());
  EXPECT_EQ(r.frame.arbitration_id(), 0x12345678U);
  EXPECT_EQ(r.frame.len, 2);
  r = parse_ok("(1.000001) can0 321#R");
  EXPECT_TRUE(r.frame.remote());
  EXPECT_EQ(r.frame.arbitration_id(), 0x321U);
  r = parse_ok("(1.000001) can0 321#R4");
  EXPECT_EQ(r.frame.len, 4);
  r = parse_ok("(1.000001) can0 7FF#");
  EXPECT_EQ(r.frame.len, 0);
  r = parse_ok("(1.000001) can0 100#00.11.22.33.44.55.66.77");
  EXPECT_EQ(r.frame.len, 8);
  EXPECT_EQ(r.frame.data[7], 0x77);
  r = parse_ok("(1.000001) can0 20000004#0004000000000000");  // error frame: controller problem
  EXPECT_TRUE(r.frame.error());
  EXPECT_FALSE(r.frame.extended());
  r = parse_ok("(1.123456789) can0 1ab#ff");
  EXPECT_EQ(r.timestamp_ns, 1123456789LL);
  EXPECT_EQ(r.frame.data[0], 0xFF);
}

TEST(CandumpParse, MalformedLines) {
  EXPECT_EQ(parse_err(""), CandumpError::kEmpty);
  EXPECT_EQ(parse_err("   \r\n"), CandumpError::kEmpty);
  EXPECT_EQ(parse_err("can0 123#00"), CandumpError::kBadTimestamp);
  EXPECT_EQ(parse_err("(12) can0 123#00"), CandumpError::kBadTimestamp);
  EXPECT_EQ(parse_err("(12.) can0 123#00"), CandumpError::kBadTimestamp);
  EXPECT_EQ(parse_err("(12.5 can0 123#00"), CandumpError::kBadTimestamp);
  EXPECT_EQ(parse_err("(1.1234567890) can0 123#00"), CandumpError::kBadTimestamp);
  EXPECT_EQ(parse_err("(9999999999999.1) can0 123#00"), CandumpError::kBadTimestamp);
  EXPECT_EQ(parse_err("(1.0)can0 123#00"), CandumpError::kBadInterface);
  EXPECT_EQ(parse_err("(1.0) "), CandumpError::kBadInterface);
  EXPECT_EQ(parse_err("(1.0) averyveryverylongname0 123#00"), CandumpError::kBadInterface);
  EXPECT_EQ(parse_err("(1.0) can0"), CandumpError::kBadId);
  EXPECT_EQ(parse_err("(1.0) can0 12#00"), CandumpError::kBadId);
  EXPECT_EQ(parse_err("(1.0) can0 1234#00"), CandumpError::kBadId);
  EXPECT_EQ(parse_err("(1.0) can0 800#00"), CandumpError::kBadId);
  EXPECT_EQ(parse_err("(1.0) can0 40000000#00"), CandumpError::kBadId);
  EXPECT_EQ(parse_err("(1.0) can0 12G#00"), CandumpError::kBadId);
  EXPECT_EQ(parse_err("(1.0) can0 123"), CandumpError::kBadId);
  EXPECT_EQ(parse_err("(1.0) can0 123#0"), CandumpError::kBadData);
  EXPECT_EQ(parse_err("(1.0) can0 123#0G"), CandumpError::kBadData);
  EXPECT_EQ(parse_err("(1.0) can0 123#001122334455667788"), CandumpError::kBadData);
  EXPECT_EQ(parse_err("(1.0) can0 123##1DEAD"), CandumpError::kFdUnsupported);
  EXPECT_EQ(parse_err("(1.0) can0 123#00 extra"), CandumpError::kTrailing);
  EXPECT_EQ(parse_err("(1.0) can0 123#Rx"), CandumpError::kTrailing);
  EXPECT_EQ(parse_err(std::string(300, 'x')), CandumpError::kTooLong);
}

// parse_candump_line takes candump -L's own lines by a fixed-width path: on every line near that shape
// (each character replaced by each of a set of characters, deleted, or doubled; lengths at each limit) it
// must give what the general parser gives, error and record alike.
TEST(CandumpParse, TheFixedWidthPathAgreesWithTheGeneralParser) {
  const std::vector<std::string> seeds{
      "(1780308000.004107) can0 110#FDFFD3FF030000BD",
      "(1780308000.004107) can0 110#FDFFD3FF030000BD\n",
      "(0000000000.000000) vcan0 7FF#\n",
      "(8999999999.999999) a 000#00\n",
      "(9000000000.000000) can0 123#0102\n",
      "(9000000000.000001) can0 123#0102\n",
      "(9999999999.999999) can0 123#0102\n",
      "(1780308000.004107) interface_15chr 123#0102030405060708\n",
      "(1780308000.004107) interface_16chrs 123#01\n",
      "(1780308000.004107) can0 800#01\n",
      "(1780308000.004107) can0 12345678#01\n",
      "(1780308000.004107) can0 123#R\n",
      "(1780308000.004107) can0 123##1AA\n",
      "(1780308000.004107) can0 123#01.02\n",
      "(1780308000.004107) can0 123#010203040506070809\n",
      "(1780308000.004107) can0 123#abcdef\r\n",
      "(1780308000.004107) can0 123#0123456789abcdef\n",
      "(1780308000.004107) can0 123#FEDCBA9876543210\n",
      "(1780308000.004107) can0 123#aAbBcCdDeEfF0919",
      "(1780308000.0041070) can0 123#01\n",
      "(178030800.004107) can0 123#01\n",
  };
  // with each edge of the digit and hex ranges the word-at-a-time paths test ('/' ':' '@' 'G' '`' 'g'), and
  // bytes with the high bit set
  const std::string alphabet = "0 9aAfFgG#(.)\t\r\nR-/:@`\x7f\x80\xb0\xc1\xe6";
  std::size_t lines = 0;
  std::size_t fast_shaped_ok = 0;
  const auto check = [&](const std::string& line) {
    CandumpRecord a{};
    CandumpRecord b{};
    a.frame.id = b.frame.id = 0xABCDU;  // `out` untouched on an error, by both
    const CandumpError ea = parse_candump_line(line, a);
    const CandumpError eb = velest::drivers::detail::parse_candump_line_general(line, b);
    ++lines;
    ASSERT_EQ(ea, eb) << line;
    ASSERT_EQ(a.timestamp_ns, b.timestamp_ns) << line;
    ASSERT_EQ(a.iface, b.iface) << line;
    ASSERT_EQ(a.frame.id, b.frame.id) << line;
    ASSERT_EQ(a.frame.len, b.frame.len) << line;
    ASSERT_EQ(a.frame.data, b.frame.data) << line;
    if (ea == CandumpError::kNone && line.size() > 19 && line[0] == '(' && line[11] == '.') {
      ++fast_shaped_ok;
    }
  };
  for (const std::string& seed : seeds) {
    check(seed);
    for (std::size_t i = 0; i < seed.size(); ++i) {
      for (const char c : alphabet) {
        std::string m = seed;
        m[i] = c;
        check(m);
      }
      check(seed.substr(0, i) + seed.substr(i + 1));           // deleted
      check(seed.substr(0, i + 1) + seed.substr(i));           // doubled
      check(seed.substr(0, i));                                // cut
      check(" " + seed.substr(0, i) + "\t" + seed.substr(i));  // spaced
    }
  }
  EXPECT_GT(lines, 10000U);
  EXPECT_GT(fast_shaped_ok, 500U);  // the fixed-width path was exercised, not just the fallback
}

TEST(CandumpFormat, MatchesCandumpAndParsesBack) {
  std::array<char, 64> buf{};
  CanFrame f{};
  f.id = 0x123;
  f.len = 4;
  f.data = {0xDE, 0xAD, 0xBE, 0xEF};
  std::size_t n = format_candump_line(1436509052249713000LL, "can0", f, buf.data(), buf.size());
  EXPECT_EQ(std::string(buf.data(), n), "(1436509052.249713) can0 123#DEADBEEF\n");
  f.id = 0x1ABCDEF0U | CanFrame::kEffFlag;
  f.len = 0;
  n = format_candump_line(5'000'123'999LL, "vcan0", f, buf.data(), buf.size());
  EXPECT_EQ(std::string(buf.data(), n), "(0000000005.000123) vcan0 1ABCDEF0#\n");
  f.id = 0x10 | CanFrame::kRtrFlag;
  n = format_candump_line(0, "can0", f, buf.data(), buf.size());
  EXPECT_EQ(std::string(buf.data(), n), "(0000000000.000000) can0 010#R\n");
  f.len = 4;  // a remote frame's DLC, as can-utils writes it
  n = format_candump_line(0, "can0", f, buf.data(), buf.size());
  EXPECT_EQ(std::string(buf.data(), n), "(0000000000.000000) can0 010#R4\n");
  f.len = 0;
  EXPECT_EQ(format_candump_line(-1, "can0", f, buf.data(), buf.size()), 0U);
  EXPECT_EQ(format_candump_line(0, "can0", f, buf.data(), 10), 0U);

  // every frame of every kind survives write + parse (microsecond timestamps)
  Encoder enc;
  for (std::size_t i = 0; i < default_layout().message_count; ++i) {
    const MessageLayout& m = default_layout().messages[i];
    const CanFrame e = encode_values(default_layout(), m.kind, m.instance, SignalValues{}, 3);
    n = format_candump_line(1'700'000'000'123'456'000LL, "can0", e, buf.data(), buf.size());
    ASSERT_GT(n, 0U);
    const CandumpRecord r = parse_ok(std::string_view(buf.data(), n));
    EXPECT_EQ(r.frame, e);
    EXPECT_EQ(r.timestamp_ns, 1'700'000'000'123'456'000LL);
  }
}

TEST(CandumpParse, NoAllocation) {
  ASSERT_TRUE(velest::platform::alloc_counter_linked());
  CandumpRecord r;
  std::array<char, 64> buf{};
  CanFrame f{};
  f.id = 0x100;
  f.len = 8;
  velest::platform::AllocationCounter c;
  std::size_t total = 0;
  for (int i = 0; i < 1000; ++i) {
    const std::size_t n = format_candump_line(i * 1000LL, "can0", f, buf.data(), buf.size());
    total += parse_candump_line(std::string_view(buf.data(), n), r) == CandumpError::kNone ? 1U : 0U;
  }
  EXPECT_EQ(c.count(), 0U);
  EXPECT_EQ(total, 1000U);
}

TEST(CandumpFiles, WriterAndReaderRoundTripAndReportBadLines) {
  const std::string path = ::testing::TempDir() + "velest_candump_test.log";
  {
    CandumpWriter w;
    ASSERT_TRUE(w.open(path.c_str()));
    Encoder enc;
    for (int k = 0; k < 100; ++k) {
      EXPECT_TRUE(w.write(1'000'000'000LL + k * 5'000'000LL, "can0", enc.encode(Imu1{.ax_mps2 = float(k) * 0.1F})));
    }
    EXPECT_FALSE(w.write(-5, "can0", CanFrame{}));
    EXPECT_EQ(w.written(), 100U);
    EXPECT_EQ(w.failures(), 1U);
    EXPECT_FALSE(w.close());  // one write failed
  }
  // append some malformed lines in the middle and at the end
  {
    std::FILE* f = std::fopen(path.c_str(), "a");
    ASSERT_NE(f, nullptr);
    std::fputs("garbage\n\n(1.5) can0 123#0\n", f);
    std::fputs(std::string(500, 'y').c_str(), f);
    std::fputs("\n(2.000000) can0 100#0011223344556677\n(3.0) can0 100##0\n", f);
    std::fclose(f);
  }
  CandumpReader r;
  ASSERT_TRUE(r.open(path.c_str()));
  std::FILE* report = std::tmpfile();
  r.report_to(report, "test.log");
  CandumpRecord rec;
  int n = 0;
  Decoder dec;
  while (r.next(rec)) {
    if (n < 100) {
      EXPECT_EQ(rec.timestamp_ns, 1'000'000'000LL + n * 5'000'000LL);
      EXPECT_TRUE(dec.decode(rec.frame).ok());
    }
    ++n;
  }
  EXPECT_EQ(n, 101);
  EXPECT_EQ(r.records(), 101U);
  EXPECT_EQ(r.malformed(), 4U);
  ASSERT_EQ(r.issue_count(), 4U);
  EXPECT_EQ(r.issues()[0].line, 101U);
  EXPECT_EQ(r.issues()[0].error, CandumpError::kBadTimestamp);
  EXPECT_EQ(r.issues()[1].line, 103U);
  EXPECT_EQ(r.issues()[1].error, CandumpError::kBadData);
  EXPECT_EQ(r.issues()[2].line, 104U);
  EXPECT_EQ(r.issues()[2].error, CandumpError::kTooLong);
  EXPECT_EQ(r.issues()[3].line, 106U);
  EXPECT_EQ(r.issues()[3].error, CandumpError::kFdUnsupported);
  std::rewind(report);
  std::array<char, 256> line{};
  ASSERT_NE(std::fgets(line.data(), int(line.size()), report), nullptr);
  EXPECT_EQ(std::string(line.data()), "test.log:101: missing or malformed (seconds.fraction) timestamp: garbage\n");
  std::fclose(report);
  EXPECT_TRUE(r.rewind());
  ASSERT_TRUE(r.next(rec));
  EXPECT_EQ(rec.timestamp_ns, 1'000'000'000LL);
  std::remove(path.c_str());

  CandumpReader missing;
  EXPECT_FALSE(missing.open("/nonexistent/velest.log"));
  EXPECT_FALSE(missing.next(rec));
}

namespace {
// The whole text a reader printed to its report sink.
std::string read_all(std::FILE* f) {
  std::rewind(f);
  std::string out;
  std::array<char, 512> buf{};
  while (std::fgets(buf.data(), static_cast<int>(buf.size()), f) != nullptr) {
    out += buf.data();
  }
  return out;
}
std::size_t count_lines(const std::string& s) { return static_cast<std::size_t>(std::count(s.begin(), s.end(), '\n')); }

// A file of `text` for a reader.
std::FILE* file_of(const std::string& text) {
  std::FILE* f = std::tmpfile();
  std::fputs(text.c_str(), f);
  std::rewind(f);
  return f;
}
}  // namespace

// A CAN FD log is thousands of malformed lines: the first few are printed,
// the rest counted, and the summary says how many of which reason.
TEST(CandumpFiles, MalformedLinesArePrintedUpToACapThenSummarised) {
  std::string text;
  for (int i = 0; i < 1000; ++i) {
    text += "(1." + std::to_string(100000 + i) + ") can0 123##1DEADBEEF\n";
  }
  text += "garbage\n(2.0) can0 100#00\n";
  std::FILE* in = file_of(text);
  std::FILE* report = std::tmpfile();
  CandumpReader r;
  r.attach(in);
  r.report_to(report, "fd.log");
  CandumpRecord rec;
  int n = 0;
  while (r.next(rec)) {
    ++n;
  }
  EXPECT_EQ(n, 1);
  EXPECT_EQ(r.malformed(), 1001U);
  EXPECT_EQ(r.malformed(CandumpError::kFdUnsupported), 1000U);
  EXPECT_EQ(r.malformed(CandumpError::kBadTimestamp), 1U);
  r.print_summary();
  const std::string out = read_all(report);
  // kPrintedIssues lines, one "further lines" notice, one summary
  EXPECT_EQ(count_lines(out), CandumpReader::kPrintedIssues + 2) << out;
  EXPECT_NE(out.find("fd.log:1: CAN FD frames are not supported: (1.100000) can0 123##1DEADBEEF\n"), std::string::npos)
      << out;
  EXPECT_NE(out.find("fd.log: 1001 malformed lines skipped (1 missing or malformed (seconds.fraction) timestamp, "
                     "1000 CAN FD frames are not supported); the first 5 shown above, first at line 1\n"),
            std::string::npos)
      << out;
  std::fclose(report);
  std::fclose(in);
}

// The reader splits lines in chunks of its own: lines across a chunk's end, a line of exactly the longest
// length and one a character longer, a long line across chunks, and a last line without its newline are
// read as fgets with a kCandumpMaxLine + 2 byte buffer would read them.
TEST(CandumpFiles, LinesAcrossChunksAndAtTheLengthLimitAreSplitAsFgetsWould) {
  std::string text;
  std::size_t lines = 0;
  // well past two of the reader's 256 KiB chunks, with lines of varying length so that chunk ends fall
  // inside lines, at their newline and just after it
  for (int i = 0; static_cast<std::size_t>(text.size()) < 600'000; ++i) {
    const int bytes = i % 9;
    std::string data;
    for (int b = 0; b < bytes; ++b) {
      data += "A5";
    }
    char stamp[32];
    std::snprintf(stamp, sizeof stamp, "(%d.%06d)", 1000 + i / 200, (i % 200) * 5000);
    text += std::string(stamp) + " can0 1" + std::to_string(i % 10) + "0#" + data + "\n";
    ++lines;
  }
  const std::string ok_line = "(5000.000000) can0 100#00";
  // exactly kCandumpMaxLine characters: read whole (a malformed line, not a too-long one)
  const std::string longest = ok_line + std::string(kCandumpMaxLine - ok_line.size(), ' ');
  ASSERT_EQ(longest.size(), kCandumpMaxLine);
  text += longest + "\n";
  // one more: too long
  text += longest + "x\n";
  // too long by far, across a chunk's end
  text += std::string(300'000, 'z') + "\n";
  text += "(5001.000000) can0 100#01";  // no newline at the end
  std::FILE* in = file_of(text);
  CandumpReader r;
  r.attach(in);
  CandumpRecord rec;
  std::size_t n = 0;
  std::int64_t last_ns = 0;
  while (r.next(rec)) {
    ++n;
    last_ns = rec.timestamp_ns;
    if (n <= lines) {
      const auto i = static_cast<int>(n - 1);
      ASSERT_EQ(rec.frame.len, i % 9) << "line " << n;
      ASSERT_EQ(rec.frame.id, static_cast<std::uint32_t>(0x100 + 0x10 * (i % 10))) << "line " << n;
      ASSERT_EQ(rec.timestamp_ns, (1000LL + i / 200) * 1'000'000'000LL + (i % 200) * 5'000'000LL) << "line " << n;
    }
  }
  EXPECT_EQ(n, lines + 2);  // the padded longest line and the last one parse (trailing blanks are allowed)
  EXPECT_EQ(last_ns, 5001'000'000'000LL);
  EXPECT_EQ(r.line_number(), lines + 4);
  EXPECT_EQ(r.malformed(), 2U);
  EXPECT_EQ(r.malformed(CandumpError::kTooLong), 2U);
  ASSERT_EQ(r.issue_count(), 2U);
  EXPECT_EQ(r.issues()[0].line, lines + 2);
  EXPECT_EQ(r.issues()[1].line, lines + 3);
  // from the start again
  ASSERT_TRUE(r.rewind());
  ASSERT_TRUE(r.next(rec));
  EXPECT_EQ(rec.timestamp_ns, 1000LL * 1'000'000'000LL);
  EXPECT_EQ(r.line_number(), 1U);
  std::fclose(in);
}

// Stamps going backwards: counted with the first line and step; a record
// whose cycle has already been fed is dropped, not fed late.
TEST(CandumpCursor, BackwardsStampsAreCountedAndLateOnesDropped) {
  std::FILE* in = file_of(
      "(10.000000) can0 100#01\n"
      "(10.004000) can0 100#02\n"
      "(10.003000) can0 100#03\n"  // back 1 ms, same cycle: fed
      "(10.006000) can0 100#04\n"
      "(10.001000) can0 100#05\n"  // back 5 ms, before the 10.005 cycle already fed: dropped
      "(10.009000) can0 100#06\n");
  CandumpReader r;
  r.attach(in);
  CandumpCursor c{r};
  std::vector<int> fed;
  const auto sink = [&fed](const CandumpRecord& rec) noexcept { fed.push_back(rec.frame.data[0]); };
  c.feed_until(10'005'000'000, sink);
  EXPECT_EQ(fed, (std::vector<int>{1, 2, 3}));
  EXPECT_EQ(c.next_line(), 4U);
  c.feed_until(10'010'000'000, sink);
  EXPECT_EQ(fed, (std::vector<int>{1, 2, 3, 4, 6}));
  EXPECT_FALSE(c.has_next());
  EXPECT_EQ(c.out_of_order(), 2U);
  EXPECT_EQ(c.dropped_late(), 1U);
  EXPECT_EQ(c.first_out_of_order_line(), 3U);
  EXPECT_EQ(c.first_out_of_order_step_ns(), 1'000'000);
  std::fclose(in);
}

// With a jump limit, a stamp far behind the one before is left for the loop
// (a jump back of the log's clock, not a late frame); after restart_time()
// (the loop re-based its clock on it) it is fed.
TEST(CandumpCursor, AJumpBackStopsTheFeedAndRestartTimeAcceptsIt) {
  std::FILE* in = file_of("(100.000000) can0 100#01\n(50.000000) can0 100#02\n(50.001000) can0 100#03\n");
  CandumpReader r;
  r.attach(in);
  CandumpCursor c{r};
  c.set_jump_limit(2'000'000'000);
  int fed = 0;
  const auto sink = [&fed](const CandumpRecord&) noexcept { ++fed; };
  c.feed_until(100'000'000'000, sink);
  EXPECT_EQ(fed, 1);
  ASSERT_TRUE(c.has_next());
  EXPECT_EQ(c.next_timestamp_ns(), 50'000'000'000);
  EXPECT_EQ(c.next_line(), 2U);
  c.feed_until(100'005'000'000, sink);  // still waiting for the loop
  EXPECT_EQ(fed, 1);
  c.restart_time();
  c.feed_until(50'005'000'000, sink);
  EXPECT_EQ(fed, 3);
  EXPECT_EQ(c.dropped_late(), 0U);
  EXPECT_EQ(c.out_of_order(), 0U);
  std::fclose(in);
}
