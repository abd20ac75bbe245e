// Run-time DBC + signal mapping -> CanLayout. Start-up code: std::string and
// std::vector are fine here; nothing of this runs in the loop.
#include "velest/drivers/dbc_loader.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

namespace velest::drivers {
namespace {

struct DbcSignal {
  std::string name;
  SignalLayout layout;
  double min{};
  double max{};
  bool multiplexed{};
  std::size_t line{};
};

struct DbcMessage {
  std::uint32_t id{};  // CanFrame::id form
  std::string name;
  std::uint8_t dlc{};
  std::uint16_t cycle_ms{};
  std::vector<DbcSignal> signals;
  std::string velest_struct;
  int velest_instance{0};
  std::size_t line{};
};

[[gnu::format(printf, 4, 5)]] bool set_error(LayoutLoadError& err, LayoutLoadError::Where where, std::size_t line,
                                             const char* fmt, ...) {
  err.where = where;
  err.line = line;
  va_list ap;
  va_start(ap, fmt);
  // va_start above initialises ap; clang-analyzer 14 misses it through std::vsnprintf.
  std::vsnprintf(err.message.data(), err.message.size(), fmt, ap);  // NOLINT(clang-analyzer-valist.Uninitialized)
  va_end(ap);
  return false;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r')) {
    s.remove_prefix(1);
  }
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) {
    s.remove_suffix(1);
  }
  return s;
}

bool is_ident_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
}

// A parsed number (std::optional<double> trips GCC 12's -Wmaybe-uninitialized).
struct Num {
  bool ok{false};
  double v{0.0};
  explicit operator bool() const { return ok; }
  double operator*() const { return v; }
};

// A cursor over one statement.
struct Cursor {
  std::string_view s;
  std::size_t p{0};
  void skip_ws() {
    while (p < s.size() && (s[p] == ' ' || s[p] == '\t' || s[p] == '\r' || s[p] == '\n')) {
      ++p;
    }
  }
  bool eat(char c) {
    skip_ws();
    if (p < s.size() && s[p] == c) {
      ++p;
      return true;
    }
    return false;
  }
  std::string_view ident() {
    skip_ws();
    const std::size_t b = p;
    while (p < s.size() && is_ident_char(s[p])) {
      ++p;
    }
    return s.substr(b, p - b);
  }
  Num number() {
    skip_ws();
    const std::size_t b = p;
    while (p < s.size() && (std::strchr("+-0123456789.eE", s[p]) != nullptr) && s[p] != '\0') {
      ++p;
    }
    if (b == p) {
      return Num{};
    }
    const std::string tok{s.substr(b, p - b)};
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(tok.c_str(), &end);
    if (end != tok.c_str() + tok.size() || errno == ERANGE || !std::isfinite(v)) {
      return Num{};
    }
    return Num{true, v};
  }
  std::optional<std::string_view> quoted() {
    skip_ws();
    if (p >= s.size() || s[p] != '"') {
      return std::nullopt;
    }
    const std::size_t b = ++p;
    while (p < s.size() && s[p] != '"') {
      ++p;
    }
    if (p >= s.size()) {
      return std::nullopt;
    }
    return s.substr(b, p++ - b);
  }
};

bool integral(double v, double lo, double hi) { return v == std::floor(v) && v >= lo && v <= hi; }

void raw_range(const DbcSignal& s, std::int64_t& rmin, std::int64_t& rmax) {
  const unsigned len = s.layout.length;
  std::int64_t lo = 0;
  std::int64_t hi = 0;
  if (len >= 64) {
    lo = s.layout.is_signed ? INT64_MIN : 0;
    hi = INT64_MAX;
  } else if (s.layout.is_signed) {
    lo = -(std::int64_t{1} << (len - 1));
    hi = (std::int64_t{1} << (len - 1)) - 1;
  } else {
    lo = 0;
    hi = (std::int64_t{1} << len) - 1;
  }
  rmin = lo;
  rmax = hi;
  if (s.min == 0.0 && s.max == 0.0) {
    return;  // DBC convention: no range given
  }
  double a = (s.min - s.layout.offset) / s.layout.factor;
  double b = (s.max - s.layout.offset) / s.layout.factor;
  if (a > b) {
    std::swap(a, b);
  }
  const double ca = std::ceil(a - 1e-9);
  const double fb = std::floor(b + 1e-9);
  if (ca > static_cast<double>(lo) && ca < static_cast<double>(hi)) {
    rmin = static_cast<std::int64_t>(ca);
  }
  if (fb < static_cast<double>(hi) && fb > static_cast<double>(lo)) {
    rmax = static_cast<std::int64_t>(fb);
  }
}

// The bits a signal occupies must lie inside the frame's payload.
bool fits(const SignalLayout& s, std::uint8_t dlc) {
  const unsigned bits = 8U * dlc;
  if (s.length == 0 || s.length > 64) {
    return false;
  }
  if (s.order == ByteOrder::kIntel) {
    return s.start_bit + s.length <= bits;
  }
  const unsigned msb_from_top = (s.start_bit / 8U) * 8U + (7U - s.start_bit % 8U);
  return msb_from_top + s.length <= bits;
}

bool parse_dbc(std::string_view text, std::vector<DbcMessage>& out, LayoutLoadError& err) {
  using W = LayoutLoadError::Where;
  std::size_t line_no = 0;
  std::size_t pos = 0;
  constexpr std::size_t kNone = static_cast<std::size_t>(-1);
  std::size_t current = kNone;  // index: `out` may reallocate
  bool in_ns = false;
  auto find_msg = [&](double id) -> DbcMessage* {
    for (DbcMessage& m : out) {
      const std::uint32_t raw = (m.id & CanFrame::kEffFlag) != 0 ? ((m.id & CanFrame::kEffMask) | 0x80000000U) : m.id;
      if (static_cast<double>(raw) == id) {
        return &m;
      }
    }
    return nullptr;
  };
  while (pos < text.size()) {
    std::size_t eol = text.find('\n', pos);
    if (eol == std::string_view::npos) {
      eol = text.size();
    }
    const std::string_view raw_line = text.substr(pos, eol - pos);
    ++line_no;
    const std::size_t start_line = line_no;
    std::string_view line = trim(raw_line);
    pos = eol + 1;
    if (line.empty()) {
      continue;
    }
    if (line.rfind("NS_", 0) == 0 && (line.size() == 3 || !is_ident_char(line[3]))) {
      in_ns = true;
      continue;
    }
    if (in_ns && (raw_line.front() == ' ' || raw_line.front() == '\t')) {
      continue;
    }
    in_ns = false;
    // statements that end with ';' may span lines inside quoted strings: gather them
    std::string stmt{line};
    const bool multi = line.rfind("CM_", 0) == 0 || line.rfind("BA_", 0) == 0 || line.rfind("VAL_", 0) == 0;
    if (multi) {
      auto complete = [](const std::string& st) {
        bool q = false;
        for (const char c : st) {
          q = c == '"' ? !q : q;
        }
        const std::string_view t = trim(st);
        return !q && !t.empty() && t.back() == ';';
      };
      while (!complete(stmt) && pos < text.size()) {
        std::size_t e2 = text.find('\n', pos);
        if (e2 == std::string_view::npos) {
          e2 = text.size();
        }
        stmt += '\n';
        stmt += text.substr(pos, e2 - pos);
        pos = e2 + 1;
        ++line_no;
      }
      if (!complete(stmt)) {
        return set_error(err, W::kDbc, start_line, "unterminated statement (missing ';' or '\"')");
      }
    }
    Cursor c{stmt};
    const std::string_view kw = c.ident();
    if (kw == "BO_") {
      const auto id = c.number();
      const std::string_view name = c.ident();
      if (!id || name.empty() || !c.eat(':')) {
        return set_error(err, W::kDbc, start_line, "malformed BO_ line");
      }
      const auto dlc = c.number();
      if (!dlc || !integral(*dlc, 0, 8)) {
        return set_error(err, W::kDbc, start_line, "message %.*s: DLC must be 0..8 (classic CAN)",
                         static_cast<int>(name.size()), name.data());
      }
      if (!integral(*id, 0, 4294967295.0)) {
        return set_error(err, W::kDbc, start_line, "message %.*s: bad identifier", static_cast<int>(name.size()),
                         name.data());
      }
      DbcMessage m;
      const auto idu = static_cast<std::uint32_t>(*id);
      if ((idu & 0x80000000U) != 0) {
        if ((idu & ~0x80000000U) > CanFrame::kEffMask) {
          return set_error(err, W::kDbc, start_line, "message %.*s: extended identifier out of range",
                           static_cast<int>(name.size()), name.data());
        }
        m.id = (idu & CanFrame::kEffMask) | CanFrame::kEffFlag;
      } else if (idu > CanFrame::kSffMask) {
        // some tools write 29-bit IDs without the flag
        if (idu > CanFrame::kEffMask) {
          return set_error(err, W::kDbc, start_line, "message %.*s: identifier out of range",
                           static_cast<int>(name.size()), name.data());
        }
        m.id = idu | CanFrame::kEffFlag;
      } else {
        m.id = idu;
      }
      m.name = std::string{name};
      m.dlc = static_cast<std::uint8_t>(*dlc);
      m.line = start_line;
      if (find_msg(*id) != nullptr) {
        return set_error(err, W::kDbc, start_line, "duplicate message identifier %.0f", *id);
      }
      out.push_back(std::move(m));
      current = out.size() - 1;
    } else if (kw == "SG_") {
      if (current == kNone) {
        return set_error(err, W::kDbc, start_line, "SG_ outside a BO_ block");
      }
      DbcMessage& cur = out[current];
      DbcSignal s;
      s.line = start_line;
      s.name = std::string{c.ident()};
      c.skip_ws();
      if (c.p < c.s.size() && c.s[c.p] != ':') {  // multiplexer indicator (M, m3, m3M)
        (void)c.ident();
        s.multiplexed = true;
      }
      const auto start = c.eat(':') ? c.number() : Num{};
      const auto len = c.eat('|') ? c.number() : Num{};
      if (s.name.empty() || !start || !len || !c.eat('@')) {
        return set_error(err, W::kDbc, start_line, "malformed SG_ line");
      }
      c.skip_ws();
      if (c.p + 1 >= c.s.size() || (c.s[c.p] != '0' && c.s[c.p] != '1') ||
          (c.s[c.p + 1] != '+' && c.s[c.p + 1] != '-')) {
        return set_error(err, W::kDbc, start_line, "signal %s: byte order/sign must be @0+ @0- @1+ @1-",
                         s.name.c_str());
      }
      s.layout.order = c.s[c.p] == '1' ? ByteOrder::kIntel : ByteOrder::kMotorola;
      s.layout.is_signed = c.s[c.p + 1] == '-';
      c.p += 2;
      const auto factor = c.eat('(') ? c.number() : Num{};
      const auto offset = c.eat(',') ? c.number() : Num{};
      const auto vmin = (c.eat(')') && c.eat('[')) ? c.number() : Num{};
      const auto vmax = c.eat('|') ? c.number() : Num{};
      if (!factor || !offset || !vmin || !vmax || !c.eat(']') || !c.quoted()) {
        return set_error(err, W::kDbc, start_line, "signal %s: malformed scaling, range or unit", s.name.c_str());
      }
      if (!integral(*start, 0, 63) || !integral(*len, 1, 64) || *factor == 0.0) {
        return set_error(err, W::kDbc, start_line, "signal %s: start bit 0..63, length 1..64, non-zero factor",
                         s.name.c_str());
      }
      s.layout.start_bit = static_cast<std::uint8_t>(*start);
      s.layout.length = static_cast<std::uint8_t>(*len);
      s.layout.factor = *factor;
      s.layout.offset = *offset;
      s.layout.present = true;
      s.min = *vmin;
      s.max = *vmax;
      if (!fits(s.layout, cur.dlc)) {
        return set_error(err, W::kDbc, start_line, "signal %s does not fit in the %u-byte frame %s", s.name.c_str(),
                         unsigned{cur.dlc}, cur.name.c_str());
      }
      raw_range(s, s.layout.raw_min, s.layout.raw_max);
      cur.signals.push_back(std::move(s));
    } else if (kw == "BA_") {
      const auto attr = c.quoted();
      if (!attr) {
        return set_error(err, W::kDbc, start_line, "malformed BA_ line");
      }
      if (c.ident() != "BO_") {
        continue;  // attributes of nodes, signals, the network: not needed
      }
      const auto id = c.number();
      DbcMessage* m = id ? find_msg(*id) : nullptr;
      if (m == nullptr) {
        return set_error(err, W::kDbc, start_line, "attribute for an unknown message");
      }
      if (*attr == "GenMsgCycleTime") {
        const auto v = c.number();
        if (!v || !integral(*v, 0, 65535)) {
          return set_error(err, W::kDbc, start_line, "GenMsgCycleTime must be 0..65535 ms");
        }
        m->cycle_ms = static_cast<std::uint16_t>(*v);
      } else if (*attr == "VelestStruct") {
        const auto v = c.quoted();
        if (!v) {
          return set_error(err, W::kDbc, start_line, "VelestStruct needs a string");
        }
        m->velest_struct = std::string{*v};
      } else if (*attr == "VelestInstance") {
        const auto v = c.number();
        if (!v || !integral(*v, 0, 15)) {
          return set_error(err, W::kDbc, start_line, "VelestInstance must be 0..15");
        }
        m->velest_instance = static_cast<int>(*v);
      }
    } else if (kw == "VERSION" || kw == "BS_" || kw == "BU_" || kw == "CM_" || kw == "BA_DEF_" || kw == "BA_DEF_DEF_" ||
               kw == "VAL_" || kw == "VAL_TABLE_" || kw == "SIG_VALTYPE_" || kw == "BO_TX_BU_" || kw == "EV_" ||
               kw == "SGTYPE_" || kw == "SIG_GROUP_" || kw == "BA_DEF_REL_" || kw == "BA_REL_" ||
               kw == "BA_DEF_DEF_REL_" || kw == "BU_SG_REL_" || kw == "CAT_DEF_" || kw == "FILTER" ||
               kw == "SG_MUL_VAL_") {
      current = kNone;  // any other statement ends a BO_ block
    } else {
      return set_error(err, W::kDbc, start_line, "unknown DBC keyword '%.*s'", static_cast<int>(kw.size()), kw.data());
    }
  }
  return true;
}

std::optional<MessageKind> kind_by_name(std::string_view name) {
  for (std::size_t k = 0; k < kMessageKindCount; ++k) {
    if (kKindNames[k] == name) {
      return static_cast<MessageKind>(k);
    }
  }
  return std::nullopt;
}

int signal_index(MessageKind kind, std::string_view name) {
  const auto names = signal_names(kind);
  for (std::size_t i = 0; i < signal_count(kind); ++i) {
    if (names[i] == name) {
      return static_cast<int>(i);
    }
  }
  return -1;
}

struct Binding {  // one mapped DBC message
  const DbcMessage* msg{};
  MessageLayout row{};
  std::size_t line{};
};

bool bind_signal(Binding& b, const DbcSignal& s, int index, double scale, double add, LayoutLoadError& err,
                 LayoutLoadError::Where where, std::size_t line) {
  if (s.multiplexed) {
    return set_error(err, where, line, "signal %s.%s is multiplexed: not supported", b.msg->name.c_str(),
                     s.name.c_str());
  }
  SignalLayout l = s.layout;
  l.factor *= scale;
  l.offset = l.offset * scale + add;
  if (index == -1) {  // counter
    if (l.length > 8 || l.is_signed) {
      return set_error(err, where, line, "counter %s.%s must be unsigned and at most 8 bits", b.msg->name.c_str(),
                       s.name.c_str());
    }
    b.row.counter = l;
    b.row.counter.raw_min = 0;
    b.row.counter.raw_max = (std::int64_t{1} << l.length) - 1;
    return true;
  }
  if (index == -2) {  // crc
    if (l.length != 8 || l.start_bit % 8 != 0 || l.order != ByteOrder::kIntel) {
      return set_error(err, where, line, "CRC %s.%s must be one whole byte (velest's CRC-8 J1850 scheme)",
                       b.msg->name.c_str(), s.name.c_str());
    }
    b.row.crc = l;
    b.row.crc.raw_min = 0;
    b.row.crc.raw_max = 255;
    return true;
  }
  auto& slot = b.row.signals[static_cast<std::size_t>(index)];
  if (slot.present) {
    return set_error(err, where, line, "velest signal mapped twice in %s", b.msg->name.c_str());
  }
  slot = l;
  return true;
}

Binding* binding_for(std::vector<Binding>& binds, const DbcMessage* m, MessageKind kind, std::uint8_t instance,
                     std::size_t line, LayoutLoadError& err, LayoutLoadError::Where where) {
  for (Binding& b : binds) {
    if (b.msg == m) {
      if (b.row.kind != kind || b.row.instance != instance) {
        set_error(err, where, line, "DBC message %s is already mapped to another velest struct/instance",
                  m->name.c_str());
        return nullptr;
      }
      return &b;
    }
    if (b.row.kind == kind && b.row.instance == instance) {
      set_error(err, where, line, "%.*s[%u] is already mapped to DBC message %s",
                static_cast<int>(kind_name(kind).size()), kind_name(kind).data(), unsigned{instance},
                b.msg->name.c_str());
      return nullptr;
    }
  }
  Binding b;
  b.msg = m;
  b.line = line;
  b.row.name = fixed_name(m->name);
  b.row.id = m->id;
  b.row.kind = kind;
  b.row.instance = instance;
  b.row.dlc = m->dlc;
  b.row.cycle_ms = m->cycle_ms;
  b.row.signal_count = static_cast<std::uint8_t>(signal_count(kind));
  binds.push_back(b);
  return &binds.back();
}

const DbcSignal* find_signal(const DbcMessage& m, std::string_view name) {
  for (const DbcSignal& s : m.signals) {
    if (s.name == name) {
      return &s;
    }
  }
  return nullptr;
}

bool map_by_attributes(const std::vector<DbcMessage>& msgs, std::vector<Binding>& binds, LayoutLoadError& err) {
  using W = LayoutLoadError::Where;
  for (const DbcMessage& m : msgs) {
    if (m.velest_struct.empty()) {
      continue;
    }
    const auto kind = kind_by_name(m.velest_struct);
    if (!kind) {
      return set_error(err, W::kDbc, m.line, "message %s: VelestStruct \"%s\" is not a velest message struct",
                       m.name.c_str(), m.velest_struct.c_str());
    }
    if (m.velest_instance >= kInstanceCounts[static_cast<std::size_t>(*kind)]) {
      return set_error(err, W::kDbc, m.line, "message %s: VelestInstance %d out of range", m.name.c_str(),
                       m.velest_instance);
    }
    Binding* b = binding_for(binds, &m, *kind, static_cast<std::uint8_t>(m.velest_instance), m.line, err, W::kDbc);
    if (b == nullptr) {
      return false;
    }
    for (const DbcSignal& s : m.signals) {
      const int idx = s.name == "counter" ? -1 : s.name == "crc" ? -2 : signal_index(*kind, s.name);
      if (idx == -1 && s.name != "counter") {
        continue;  // a signal velest does not use
      }
      if (!bind_signal(*b, s, idx, 1.0, 0.0, err, W::kDbc, s.line)) {
        return false;
      }
    }
  }
  return true;
}

bool map_by_file(std::string_view mapping, const std::vector<DbcMessage>& msgs, std::vector<Binding>& binds,
                 LayoutLoadError& err) {
  using W = LayoutLoadError::Where;
  std::size_t line_no = 0;
  std::size_t pos = 0;
  while (pos <= mapping.size()) {
    std::size_t eol = mapping.find('\n', pos);
    if (eol == std::string_view::npos) {
      eol = mapping.size();
    }
    std::string_view line = mapping.substr(pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    if (const std::size_t hash = line.find('#'); hash != std::string_view::npos) {
      line = line.substr(0, hash);
    }
    line = trim(line);
    if (line.empty()) {
      if (eol == mapping.size()) {
        break;
      }
      continue;
    }
    Cursor c{line};
    const std::string_view sname = c.ident();
    const auto kind = kind_by_name(sname);
    if (!kind) {
      return set_error(err, W::kMapping, line_no, "'%.*s' is not a velest message struct",
                       static_cast<int>(sname.size()), sname.data());
    }
    std::uint8_t instance = 0;
    if (c.eat('[')) {
      const auto v = c.number();
      if (!v || !c.eat(']') || !integral(*v, 0, 15) || *v >= kInstanceCounts[static_cast<std::size_t>(*kind)]) {
        return set_error(err, W::kMapping, line_no, "bad instance for %.*s (0..%u)", static_cast<int>(sname.size()),
                         sname.data(), unsigned{kInstanceCounts[static_cast<std::size_t>(*kind)]} - 1U);
      }
      instance = static_cast<std::uint8_t>(*v);
    }
    const std::string_view vsig = c.eat('.') ? c.ident() : std::string_view{};
    const int idx = vsig == "counter" ? -1 : vsig == "crc" ? -2 : signal_index(*kind, vsig);
    if (vsig.empty() || (idx == -1 && vsig != "counter")) {
      return set_error(err, W::kMapping, line_no, "'%.*s' is not a signal of %.*s", static_cast<int>(vsig.size()),
                       vsig.data(), static_cast<int>(sname.size()), sname.data());
    }
    const std::string_view dmsg = c.eat('=') ? c.ident() : std::string_view{};
    const std::string_view dsig = c.eat('.') ? c.ident() : std::string_view{};
    if (dmsg.empty() || dsig.empty()) {
      return set_error(err, W::kMapping, line_no, "expected '<Struct>.<signal> = <DBC message>.<DBC signal>'");
    }
    double scale = 1.0;
    double add = 0.0;
    if (c.eat('*')) {
      const auto v = c.number();
      if (!v || *v == 0.0) {
        return set_error(err, W::kMapping, line_no, "bad scale after '*'");
      }
      scale = *v;
    }
    c.skip_ws();
    if (c.p < c.s.size() && (c.s[c.p] == '+' || c.s[c.p] == '-')) {
      const bool neg = c.s[c.p] == '-';
      ++c.p;
      const auto v = c.number();
      if (!v) {
        return set_error(err, W::kMapping, line_no, "bad offset");
      }
      add = neg ? -*v : *v;
    }
    c.skip_ws();
    if (c.p != c.s.size()) {
      return set_error(err, W::kMapping, line_no, "unexpected text after the mapping");
    }
    const DbcMessage* m = nullptr;
    for (const DbcMessage& mm : msgs) {
      if (mm.name == dmsg) {
        m = &mm;
      }
    }
    if (m == nullptr) {
      return set_error(err, W::kMapping, line_no, "DBC has no message '%.*s'", static_cast<int>(dmsg.size()),
                       dmsg.data());
    }
    const DbcSignal* s = find_signal(*m, dsig);
    if (s == nullptr) {
      return set_error(err, W::kMapping, line_no, "DBC message %s has no signal '%.*s'", m->name.c_str(),
                       static_cast<int>(dsig.size()), dsig.data());
    }
    Binding* b = binding_for(binds, m, *kind, instance, line_no, err, W::kMapping);
    if (b == nullptr || !bind_signal(*b, *s, idx, scale, add, err, W::kMapping, line_no)) {
      return false;
    }
    if (eol == mapping.size()) {
      break;
    }
  }
  return true;
}

bool read_file(const char* path, std::string& out) {
  std::FILE* f = std::fopen(path, "rb");
  if (f == nullptr) {
    return false;
  }
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  while ((n = std::fread(buf.data(), 1, buf.size(), f)) > 0) {
    out.append(buf.data(), n);
  }
  const bool ok = std::ferror(f) == 0;
  std::fclose(f);
  return ok;
}

}  // namespace

bool load_can_layout(std::string_view dbc, std::string_view mapping, CanLayout& out, LayoutLoadError& err) {
  using W = LayoutLoadError::Where;
  err = LayoutLoadError{};
  std::vector<DbcMessage> msgs;
  if (!parse_dbc(dbc, msgs, err)) {
    return false;
  }
  if (msgs.size() > 4096) {
    return set_error(err, W::kDbc, 0, "more than 4096 messages");
  }
  std::vector<Binding> binds;
  binds.reserve(kMaxMessages + 1);
  const bool ok = trim(mapping).empty() ? map_by_attributes(msgs, binds, err) : map_by_file(mapping, msgs, binds, err);
  if (!ok) {
    return false;
  }
  if (binds.empty()) {
    return set_error(err, trim(mapping).empty() ? W::kDbc : W::kMapping, 0,
                     "nothing mapped: no VelestStruct attributes in the DBC and no mapping lines");
  }
  if (binds.size() > kMaxMessages) {
    return set_error(err, W::kMapping, 0, "more than %zu mapped messages", kMaxMessages);
  }
  std::sort(binds.begin(), binds.end(), [](const Binding& a, const Binding& b) { return a.row.id < b.row.id; });
  CanLayout l{};
  l.message_count = static_cast<std::uint8_t>(binds.size());
  for (std::size_t i = 0; i < binds.size(); ++i) {
    l.messages[i] = binds[i].row;
  }
  out = l;
  return true;
}

bool load_can_layout_files(const char* dbc_path, const char* mapping_path, CanLayout& out, LayoutLoadError& err) {
  std::string dbc;
  std::string map;
  if (!read_file(dbc_path, dbc)) {
    return set_error(err, LayoutLoadError::Where::kFile, 0, "cannot read DBC file %s: %s", dbc_path,
                     std::strerror(errno));
  }
  if (mapping_path != nullptr && mapping_path[0] != '\0' && !read_file(mapping_path, map)) {
    return set_error(err, LayoutLoadError::Where::kFile, 0, "cannot read mapping file %s: %s", mapping_path,
                     std::strerror(errno));
  }
  return load_can_layout(dbc, map, out, err);
}

}  // namespace velest::drivers
