#include "velest/app/config_reader.hpp"

#include <toml++/toml.h>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "velest/platform/read_file.hpp"

namespace velest::app {
namespace {

std::string key_name(std::string_view table, std::string_view key) {
  std::string s;
  if (!table.empty()) {
    s.append("[").append(table).append("].");
  }
  s.append(key);
  return s;
}

const toml::node* find(const toml::table* root, std::string_view table, std::string_view key) {
  if (root == nullptr) {
    return nullptr;
  }
  const toml::table* t = root;
  if (!table.empty()) {
    t = root->get_as<toml::table>(table);
    if (t == nullptr) {
      return nullptr;
    }
  }
  return t->get(key);
}

std::string describe(const toml::node& n) {
  std::ostringstream os;
  if (const auto* s = n.as_string()) {
    os << '"' << s->get() << '"';
  } else if (n.is_table()) {
    os << "a table";
  } else if (const auto* a = n.as_array()) {
    os << "an array of " << a->size();
  } else {
    n.visit([&os](const auto& v) { os << v; });
  }
  return os.str();
}

std::optional<double> as_number(const toml::node& n) {
  if (const auto* f = n.as_floating_point()) {
    return f->get();
  }
  if (const auto* i = n.as_integer()) {
    return static_cast<double>(i->get());
  }
  return std::nullopt;
}

}  // namespace

std::optional<std::string> toml_text_problem(std::string_view text) {
  enum class State : std::uint8_t { kCode, kComment, kBasic, kLiteral, kMlBasic, kMlLiteral };
  State st = State::kCode;
  std::size_t line = 1;
  std::size_t col = 0;
  bool after_line_escape = false;  // multi-line basic string: "\" at the end of a line, whitespace being trimmed
  // Where a quote opens a string, as toml++ reads it: outside a bare token (a key, a number, a
  // malformed value: toml++ reads one on to a value terminator, whitespace ] } , #, classifying every
  // character) and after = [ , { or at a line's start. A line's first '=' outside brackets ends its
  // key. Conservative: a quote inside a token (x."y", key="v" inside an inline table) counts as code.
  char prev = '\n';  // the last delimiter of code on this line ('\n': none yet)
  bool in_token = false;
  bool eq_seen = false;
  int depth = 0;  // [ and { open outside strings
  const auto opens_string = [&] {
    return !in_token && (prev == '=' || prev == '[' || prev == ',' || prev == '{' || prev == '\n');
  };
  const auto at = [&](const char* what) { return std::to_string(line) + ":" + std::to_string(col) + ": " + what; };
  // toml++ looks at what follows a backslash in a basic string (for a line-ending backslash) with the
  // same table: a backslash, optional spaces or tabs, then a non-ASCII character (never a TOML escape).
  constexpr const char* kBackslashNonAscii = "a backslash before a non-ASCII character in a string (not a TOML escape)";
  const auto non_ascii_after_backslash = [&text](std::size_t i) {
    std::size_t j = i + 1;
    while (j < text.size() && (text[j] == ' ' || text[j] == '\t')) {
      ++j;
    }
    return j < text.size() && static_cast<unsigned char>(text[j]) >= 0x80;
  };
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    const auto u = static_cast<unsigned char>(c);
    ++col;
    const auto starts = [&](std::string_view s) { return text.substr(i, s.size()) == s; };
    if (c == '\n') {
      ++line;
      col = 0;
      prev = '\n';
      in_token = false;
      eq_seen = false;
      if (st == State::kComment) {
        st = State::kCode;
      }
      continue;
    }
    switch (st) {
      case State::kCode:
        if (u >= 0x80) {
          return at("a non-ASCII character outside a string or a comment (TOML allows it only there)");
        }
        if (c == ' ' || c == '\t') {
          in_token = false;
          break;
        }
        if (in_token && (c == ']' || c == '}' || c == ',' || c == '#' || (c == '=' && !eq_seen && depth == 0))) {
          in_token = false;  // a value terminator, or the end of the line's key
        }
        if (in_token) {
          break;
        }
        if (c == '#') {
          st = State::kComment;
        } else if ((c == '"' || c == '\'') && opens_string()) {
          if (starts("\"\"\"")) {
            st = State::kMlBasic;
            i += 2;
          } else if (starts("'''")) {
            st = State::kMlLiteral;
            i += 2;
          } else {
            st = c == '"' ? State::kBasic : State::kLiteral;
          }
        } else if (c == '=' || c == '[' || c == ']' || c == '{' || c == '}' || c == ',') {
          eq_seen = eq_seen || c == '=';
          depth = c == '[' || c == '{' ? depth + 1 : (c == ']' || c == '}') && depth > 0 ? depth - 1 : depth;
          prev = c;
        } else {
          in_token = true;
        }
        break;
      case State::kComment:
        break;
      case State::kBasic:
        if (c == '\\') {
          if (non_ascii_after_backslash(i)) {
            return at(kBackslashNonAscii);
          }
          ++i;  // the escaped character (a quote or a backslash) does not end the string
        } else if (c == '"') {
          st = State::kCode;
          prev = '"';  // a string closed: what follows is not a string's start
        }
        break;
      case State::kLiteral:
        if (c == '\'') {
          st = State::kCode;
          prev = '"';  // a string closed: what follows is not a string's start
        }
        break;
      case State::kMlBasic:
        if (after_line_escape) {
          if (c == ' ' || c == '\t' || c == '\r') {
            break;
          }
          if (u >= 0x80) {
            return at("a non-ASCII character right after a line-ending backslash in a multi-line string");
          }
          after_line_escape = false;
        }
        if (c == '\\') {
          if (non_ascii_after_backslash(i)) {
            return at(kBackslashNonAscii);
          }
          std::size_t j = i + 1;
          while (j < text.size() && (text[j] == ' ' || text[j] == '\t' || text[j] == '\r')) {
            ++j;
          }
          if (j < text.size() && text[j] == '\n') {
            after_line_escape = true;
          } else {
            ++i;
          }
        } else if (starts("\"\"\"")) {
          st = State::kCode;
          prev = '"';  // a string closed: what follows is not a string's start
          i += 2;
        }
        break;
      case State::kMlLiteral:
        if (starts("'''")) {
          st = State::kCode;
          prev = '"';  // a string closed: what follows is not a string's start
          i += 2;
        }
        break;
    }
  }
  return std::nullopt;
}

ConfigReader::ConfigReader(std::unique_ptr<toml::table> root, std::string origin, std::vector<std::string> errors)
    : root_{std::move(root)}, origin_{std::move(origin)}, errors_{std::move(errors)} {}
ConfigReader::ConfigReader(ConfigReader&&) noexcept = default;
ConfigReader& ConfigReader::operator=(ConfigReader&&) noexcept = default;
ConfigReader::~ConfigReader() = default;

ConfigReader ConfigReader::from_file(const std::string& path) {
  std::vector<std::uint8_t> bytes;
  if (const auto err = platform::read_file(path, bytes)) {
    return ConfigReader{nullptr, path, {path + ": " + *err}};
  }
  return from_string({reinterpret_cast<const char*>(bytes.data()), bytes.size()}, path);
}

ConfigReader ConfigReader::from_string(std::string_view text, std::string origin) {
  if (const auto problem = toml_text_problem(text)) {
    return ConfigReader{nullptr, origin, {origin + ":" + *problem}};
  }
  try {
    return ConfigReader{std::make_unique<toml::table>(toml::parse(text, origin)), origin, {}};
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << origin << ':' << e.source().begin.line << ':' << e.source().begin.column << ": " << e.description();
    return ConfigReader{nullptr, std::move(origin), {os.str()}};
  }
}

void ConfigReader::mark(std::string_view table, std::string_view key) { read_.insert(key_name(table, key)); }

void ConfigReader::fail(std::string_view table, std::string_view key, const std::string& what) {
  errors_.push_back(origin_ + ": " + key_name(table, key) + ": " + what);
}

void ConfigReader::retired(std::string_view table, std::string_view key, const std::string& why) {
  if (has(table, key)) {
    mark(table, key);
    fail(table, key, "no longer used: " + why);
  }
}

bool ConfigReader::has(std::string_view table, std::string_view key) const {
  return find(root_.get(), table, key) != nullptr;
}

bool ConfigReader::has_table(std::string_view table) const {
  return root_ != nullptr && root_->get_as<toml::table>(table) != nullptr;
}

double ConfigReader::number(std::string_view table, std::string_view key, double min, double max) {
  mark(table, key);
  const toml::node* n = find(root_.get(), table, key);
  if (n == nullptr) {
    if (root_ != nullptr) {
      fail(table, key, "missing (a number in [" + std::to_string(min) + ", " + std::to_string(max) + "] is required)");
    }
    return min;
  }
  const auto v = as_number(*n);
  if (!v) {
    fail(table, key, "expected a number, got " + describe(*n));
    return min;
  }
  if (!std::isfinite(*v) || *v < min || *v > max) {
    std::ostringstream os;
    os << "value " << *v << " is out of range [" << min << ", " << max << "]";
    fail(table, key, os.str());
    return min;
  }
  return *v;
}

std::int64_t ConfigReader::integer(std::string_view table, std::string_view key, std::int64_t min, std::int64_t max) {
  mark(table, key);
  const toml::node* n = find(root_.get(), table, key);
  if (n == nullptr) {
    if (root_ != nullptr) {
      fail(table, key,
           "missing (an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "] is required)");
    }
    return min;
  }
  const auto* i = n->as_integer();
  if (i == nullptr) {
    fail(table, key, "expected an integer, got " + describe(*n));
    return min;
  }
  if (i->get() < min || i->get() > max) {
    fail(table, key,
         "value " + std::to_string(i->get()) + " is out of range [" + std::to_string(min) + ", " + std::to_string(max) +
             "]");
    return min;
  }
  return i->get();
}

std::string ConfigReader::string(std::string_view table, std::string_view key) {
  mark(table, key);
  const toml::node* n = find(root_.get(), table, key);
  if (n == nullptr) {
    if (root_ != nullptr) {
      fail(table, key, "missing (a string is required)");
    }
    return {};
  }
  const auto* s = n->as_string();
  if (s == nullptr) {
    fail(table, key, "expected a string, got " + describe(*n));
    return {};
  }
  return s->get();
}

bool ConfigReader::boolean(std::string_view table, std::string_view key) {
  mark(table, key);
  const toml::node* n = find(root_.get(), table, key);
  if (n == nullptr) {
    if (root_ != nullptr) {
      fail(table, key, "missing (true or false is required)");
    }
    return false;
  }
  const auto* b = n->as_boolean();
  if (b == nullptr) {
    fail(table, key, "expected true or false, got " + describe(*n));
    return false;
  }
  return b->get();
}

std::size_t ConfigReader::choice(std::string_view table, std::string_view key,
                                 const std::vector<std::string_view>& choices) {
  const std::string s = string(table, key);
  for (std::size_t i = 0; i < choices.size(); ++i) {
    if (choices[i] == s) {
      return i;
    }
  }
  const toml::node* n = find(root_.get(), table, key);
  if (n != nullptr && n->is_string()) {
    std::string list;
    for (const auto c : choices) {
      list.append(list.empty() ? "" : ", ").append("\"").append(c).append("\"");
    }
    fail(table, key, "\"" + s + "\" is not one of " + list);
  }
  return 0;
}

void ConfigReader::read_numbers(std::string_view table, std::string_view key, double min, double max, double* out,
                                std::size_t n) {
  mark(table, key);
  const toml::node* node = find(root_.get(), table, key);
  if (node == nullptr) {
    if (root_ != nullptr) {
      fail(table, key, "missing (an array of " + std::to_string(n) + " numbers is required)");
    }
    return;
  }
  const auto* arr = node->as_array();
  if (arr == nullptr || arr->size() != n) {
    fail(table, key, "expected an array of " + std::to_string(n) + " numbers, got " + describe(*node));
    return;
  }
  for (std::size_t i = 0; i < n; ++i) {
    const auto v = as_number(*arr->get(i));
    if (!v || !std::isfinite(*v) || *v < min || *v > max) {
      std::ostringstream os;
      os << "element " << i << " (" << describe(*arr->get(i)) << ") is not a number in [" << min << ", " << max << "]";
      fail(table, key, os.str());
      return;
    }
    out[i] = *v;
  }
}

double ConfigReader::number_or(std::string_view table, std::string_view key, double min, double max, double fallback) {
  if (!has(table, key)) {
    mark(table, key);
    return fallback;
  }
  return number(table, key, min, max);
}

std::int64_t ConfigReader::integer_or(std::string_view table, std::string_view key, std::int64_t min, std::int64_t max,
                                      std::int64_t fallback) {
  if (!has(table, key)) {
    mark(table, key);
    return fallback;
  }
  return integer(table, key, min, max);
}

std::string ConfigReader::string_or(std::string_view table, std::string_view key, std::string fallback) {
  if (!has(table, key)) {
    mark(table, key);
    return fallback;
  }
  return string(table, key);
}

bool ConfigReader::boolean_or(std::string_view table, std::string_view key, bool fallback) {
  if (!has(table, key)) {
    mark(table, key);
    return fallback;
  }
  return boolean(table, key);
}

std::size_t ConfigReader::choice_or(std::string_view table, std::string_view key,
                                    const std::vector<std::string_view>& choices, std::size_t fallback) {
  if (!has(table, key)) {
    mark(table, key);
    return fallback;
  }
  return choice(table, key, choices);
}

void ConfigReader::reject_unread(const std::vector<std::string_view>& tables) {
  if (root_ == nullptr) {
    return;
  }
  for (const auto& [name, node] : *root_) {
    const std::string_view tname = name.str();
    const bool selected = tables.empty() || std::find(tables.begin(), tables.end(), tname) != tables.end();
    if (!selected) {
      continue;
    }
    const auto* t = node.as_table();
    if (t == nullptr) {
      if (read_.count(std::string{tname}) == 0) {
        errors_.push_back(origin_ + ": " + std::string{tname} + ": unknown key");
      }
      continue;
    }
    bool table_known = false;
    for (const auto& k : read_) {
      if (k.rfind("[" + std::string{tname} + "].", 0) == 0) {
        table_known = true;
        break;
      }
    }
    if (!table_known) {
      errors_.push_back(origin_ + ": [" + std::string{tname} + "]: unknown table");
      continue;
    }
    for (const auto& [k, v] : *t) {
      (void)v;
      if (read_.count(key_name(tname, k.str())) == 0) {
        errors_.push_back(origin_ + ": " + key_name(tname, k.str()) + ": unknown key");
      }
    }
  }
}

}  // namespace velest::app
