#pragma once
/// @file
/// Typed access to a TOML configuration file with precise errors.
///
/// Every read names its key (`[vehicle].gear_ratio`) and the file, so a bad or
/// missing value is reported as one line that says exactly what to fix. Keys
/// that are present but never read are reported too: a misspelt key must not
/// silently fall back to a default. Used at start-up only (allocates, may use
/// exceptions internally; nothing here is on the cyclic path).

#include <array>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

namespace toml {
inline namespace v3 {
class table;
}
}  // namespace toml

namespace velest::app {

/// Text that TOML 1.0 refuses and toml++ 3.3 (Debian 12's) must not see: a
/// non-ASCII character outside a string or a comment (a Greek letter in a bare
/// key, a no-break space between tokens), or right after a line-ending
/// backslash in a multi-line string. toml++ classifies such characters with a
/// table that reaches __builtin_unreachable for U+00A1..U+0499 (found by
/// fuzzing: undefined behaviour). Returns "<line>:<column>: <what>", or
/// nullopt for text that may be parsed. Every TOML file velest reads goes
/// through this first (ConfigReader, velest-import's mapping).
[[nodiscard]] std::optional<std::string> toml_text_problem(std::string_view text);

class ConfigReader {
 public:
  /// Parses `path`. On a syntax error, ok() is false and errors() holds it.
  static ConfigReader from_file(const std::string& path);
  /// Parses TOML text; `origin` names it in messages.
  static ConfigReader from_string(std::string_view text, std::string origin);

  ConfigReader(ConfigReader&&) noexcept;
  ConfigReader& operator=(ConfigReader&&) noexcept;
  ~ConfigReader();

  /// Required values: record an error naming the key when missing or invalid.
  double number(std::string_view table, std::string_view key, double min, double max);
  std::int64_t integer(std::string_view table, std::string_view key, std::int64_t min, std::int64_t max);
  std::string string(std::string_view table, std::string_view key);
  bool boolean(std::string_view table, std::string_view key);
  template <std::size_t N>
  std::array<double, N> numbers(std::string_view table, std::string_view key, double min, double max) {
    std::array<double, N> out{};
    read_numbers(table, key, min, max, out.data(), N);
    return out;
  }
  /// One of `choices`; returns its index.
  std::size_t choice(std::string_view table, std::string_view key, const std::vector<std::string_view>& choices);

  /// Optional values: `fallback` when absent, an error when present but invalid.
  double number_or(std::string_view table, std::string_view key, double min, double max, double fallback);
  std::int64_t integer_or(std::string_view table, std::string_view key, std::int64_t min, std::int64_t max,
                          std::int64_t fallback);
  std::string string_or(std::string_view table, std::string_view key, std::string fallback);
  bool boolean_or(std::string_view table, std::string_view key, bool fallback);
  std::size_t choice_or(std::string_view table, std::string_view key, const std::vector<std::string_view>& choices,
                        std::size_t fallback);
  [[nodiscard]] bool has(std::string_view table, std::string_view key) const;
  [[nodiscard]] bool has_table(std::string_view table) const;

  /// Records an error about a key that the caller validated itself.
  void fail(std::string_view table, std::string_view key, const std::string& what);
  /// A key velest no longer reads: when present, an error "no longer used: <why>" in place of
  /// reject_unread()'s "unknown key", so that an older file's reader learns what became of it.
  void retired(std::string_view table, std::string_view key, const std::string& why);

  /// Adds an error for every key of `tables` (or every table when empty) that
  /// was not read. Call after all reads.
  void reject_unread(const std::vector<std::string_view>& tables = {});

  [[nodiscard]] bool ok() const noexcept { return errors_.empty(); }
  /// One line per problem: "<origin>: [table].key: <what>".
  [[nodiscard]] const std::vector<std::string>& errors() const noexcept { return errors_; }
  [[nodiscard]] const std::string& origin() const noexcept { return origin_; }

 private:
  ConfigReader(std::unique_ptr<toml::table> root, std::string origin, std::vector<std::string> errors);
  void read_numbers(std::string_view table, std::string_view key, double min, double max, double* out, std::size_t n);
  void mark(std::string_view table, std::string_view key);

  std::unique_ptr<toml::table> root_;
  std::string origin_;
  std::vector<std::string> errors_;
  std::set<std::string> read_;
};

}  // namespace velest::app
