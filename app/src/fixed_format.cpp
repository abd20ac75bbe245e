#include "velest/app/fixed_format.hpp"

#include <charconv>
#include <cmath>
#include <cstring>

namespace velest::app {
namespace {

constexpr std::array<double, 10> kPow10{{1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9}};
constexpr std::array<std::uint64_t, 10> kPow10u{
    {1, 10, 100, 1'000, 10'000, 100'000, 1'000'000, 10'000'000, 100'000'000, 1'000'000'000}};

// "00" to "99".
constexpr std::array<char, 200> kPairs = [] {
  std::array<char, 200> t{};
  for (std::size_t i = 0; i < 100; ++i) {
    t[2 * i] = static_cast<char>('0' + i / 10);
    t[2 * i + 1] = static_cast<char>('0' + i % 10);
  }
  return t;
}();

// The decimal digits of n: their number.
std::size_t digit_count(std::uint64_t n) noexcept {
  std::size_t k = 1;
  while (n >= 10) {
    n /= 10;
    ++k;
  }
  return k;
}

// n as exactly `len` digits (zero-padded; n < 10^len), written backwards from out + len. Returns out + len.
char* put_digits_exactly(std::uint64_t n, std::size_t len, char* out) noexcept {
  char* p = out + len;
  while (p - out >= 2) {
    const std::uint64_t q = n / 100;
    p -= 2;
    std::memcpy(p, &kPairs[static_cast<std::size_t>(2 * (n - q * 100))], 2);
    n = q;
  }
  if (p != out) {
    *--p = static_cast<char>('0' + n);
  }
  return out + len;
}

// Digits of n, most significant first, at least `width` of them (zero-padded). Returns the end.
char* put_digits(std::uint64_t n, int width, char* out) noexcept {
  const std::size_t k = digit_count(n);
  const auto w = static_cast<std::size_t>(width);
  return put_digits_exactly(n, k > w ? k : w, out);
}

}  // namespace

std::size_t format_fixed(double v, int decimals, char* out) noexcept {
  if (decimals < 0 || decimals > 9) {
    return 0;
  }
  const auto d = static_cast<std::size_t>(decimals);
  // Fast path: s = |v| 10^d in double is within s 2^-53 of the exact product, so when s is
  // further than twice that from a half-integer, rounding s gives the exactly rounded digits.
  // Near a half-integer (a tie, or too close to tell), and for large or non-finite v, the
  // standard library's exact conversion writes them (std::to_chars rounds as printf does).
  const double a = std::fabs(v);
  const double s = a * kPow10[d];
  if (s < 0x1p52) {                          // also false for NaN
    const double r = (s + 0x1p52) - 0x1p52;  // s rounded to an integer, ties to even (as nearbyint, without the call)
    const double margin = 0.5 - std::fabs(s - r);
    if (margin > s * 0x1p-52 + 0x1p-60) {
      const auto n = static_cast<std::uint64_t>(r);
      char* p = out;
      if (std::signbit(v)) {
        *p++ = '-';
      }
      p = put_digits(n / kPow10u[d], 1, p);
      if (d > 0) {
        *p++ = '.';
        p = put_digits_exactly(n % kPow10u[d], d, p);
      }
      return static_cast<std::size_t>(p - out);
    }
  }
  const std::to_chars_result res = std::to_chars(out, out + kMaxFixedChars, v, std::chars_format::fixed, decimals);
  return res.ec == std::errc{} ? static_cast<std::size_t>(res.ptr - out) : 0;
}

void CsvRow::room(std::size_t n) noexcept {
  if (n_ + n + 2 > buf_.size()) {  // + the separator and the row's final '\n'
    if (f_ != nullptr) {
      (void)fwrite_unlocked(buf_.data(), 1, n_, f_);  // one writer per stream
    }
    n_ = 0;
  }
}

void CsvRow::fixed(double v, int decimals) noexcept {
  room(kMaxFixedChars);
  sep();
  n_ += format_fixed(v, decimals, buf_.data() + n_);
}

void CsvRow::uint(std::uint64_t n) noexcept {
  room(20);
  sep();
  n_ = static_cast<std::size_t>(put_digits(n, 1, buf_.data() + n_) - buf_.data());
}

void CsvRow::end() noexcept {
  if (ended_) {
    return;
  }
  ended_ = true;
  buf_[n_++] = '\n';
  if (f_ != nullptr) {
    (void)fwrite_unlocked(buf_.data(), 1, n_, f_);  // one writer per stream
  }
  n_ = 0;
}

}  // namespace velest::app
