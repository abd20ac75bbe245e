#include "velest/app/fixed_format.hpp"

#include <charconv>
#include <cmath>
#include <cstring>
#include <utility>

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

// n < 10^Len as exactly Len digits. Each pair of digits comes from n by its own division by a constant,
// so they do not wait on each other as put_digits_exactly()'s chain does (the CSV's 6 decimals).
template <std::size_t Len>
char* put_digits_fixed(std::uint64_t n, char* out) noexcept {
  if constexpr (Len % 2 == 1) {
    out[0] = static_cast<char>('0' + n / kPow10u[Len - 1]);
  }
  [&]<std::size_t... K>(std::index_sequence<K...>) noexcept {
    ((std::memcpy(out + Len % 2 + 2 * K,
                  &kPairs[static_cast<std::size_t>(2 * (n / kPow10u[Len - Len % 2 - 2 - 2 * K] % 100))], 2)),
     ...);
  }
  (std::make_index_sequence<Len / 2>{});
  return out + Len;
}

// Digits of n, most significant first, at least `width` of them (zero-padded). Returns the end.
char* put_digits(std::uint64_t n, int width, char* out) noexcept {
  const std::size_t k = digit_count(n);
  const auto w = static_cast<std::size_t>(width);
  return put_digits_exactly(n, k > w ? k : w, out);
}

// The integer part: one or two digits directly (speeds and accelerations), longer ones by put_digits().
char* put_integer(std::uint64_t n, char* out) noexcept {
  if (n < 10) {
    *out = static_cast<char>('0' + n);
    return out + 1;
  }
  if (n < 100) {
    std::memcpy(out, &kPairs[static_cast<std::size_t>(2 * n)], 2);
    return out + 2;
  }
  return put_digits(n, 1, out);
}

// Six decimals of f < 10^6 as three pairs of digits from one product: f 429497 / 2^32 is f / 10^4 plus less
// than 6.3e-5 (429497 is 2^32 / 10^4 rounded up, by 0.2704), and each later pair comes from the fraction
// left times 100, that excess with it: 100 times it after the second pair's product, 10^4 times it (0.63)
// after the third's, never enough to reach the next integer. Test FixedFormat.EverySixDigitFraction.
char* put_six_digits(std::uint64_t f, char* out) noexcept {
  constexpr std::uint64_t kLow = 0xFFFF'FFFFU;
  std::uint64_t y = f * 429'497U;
  std::memcpy(out, &kPairs[static_cast<std::size_t>(2 * (y >> 32U))], 2);
  y = (y & kLow) * 100U;
  std::memcpy(out + 2, &kPairs[static_cast<std::size_t>(2 * (y >> 32U))], 2);
  y = (y & kLow) * 100U;
  std::memcpy(out + 4, &kPairs[static_cast<std::size_t>(2 * (y >> 32U))], 2);
  return out + 6;
}

// The standard library's exact conversion (std::to_chars rounds as printf does), out of the fast path's way.
template <std::size_t D>
[[gnu::noinline]] std::size_t format_fixed_exact(double v, char* out) noexcept {
  const std::to_chars_result res =
      std::to_chars(out, out + kMaxFixedChars, v, std::chars_format::fixed, static_cast<int>(D));
  return res.ec == std::errc{} ? static_cast<std::size_t>(res.ptr - out) : 0;
}

template <std::size_t D>
inline std::size_t format_fixed_d(double v, char* out) noexcept {
  // Fast path: s = |v| 10^D in double is within s 2^-53 of the exact product, so when s is
  // further than twice that from a half-integer, rounding s gives the exactly rounded digits.
  // Near a half-integer (a tie, or too close to tell), and for large or non-finite v, the
  // exact conversion writes them.
  const double a = std::fabs(v);
  const double s = a * kPow10[D];
  if (s < 0x1p52) {                          // also false for NaN
    const double r = (s + 0x1p52) - 0x1p52;  // s rounded to an integer, ties to even (as nearbyint, without the call)
    const double margin = 0.5 - std::fabs(s - r);
    if (margin > s * 0x1p-52 + 0x1p-60) {
      const auto n = static_cast<std::uint64_t>(static_cast<std::int64_t>(r));  // r < 2^52
      char* p = out;
      if (std::signbit(v)) {
        *p++ = '-';
      }
      const std::uint64_t whole = n / kPow10u[D];
      p = put_integer(whole, p);
      if constexpr (D == 6) {
        *p++ = '.';
        p = put_six_digits(n - whole * kPow10u[D], p);
      } else if constexpr (D > 0) {
        *p++ = '.';
        p = put_digits_fixed<D>(n - whole * kPow10u[D], p);
      }
      return static_cast<std::size_t>(p - out);
    }
  }
  return format_fixed_exact<D>(v, out);
}

}  // namespace

std::size_t format_fixed(double v, int decimals, char* out) noexcept {
  // One instance per number of decimals, so that every division is by a constant.
  switch (decimals) {
    case 0:
      return format_fixed_d<0>(v, out);
    case 1:
      return format_fixed_d<1>(v, out);
    case 2:
      return format_fixed_d<2>(v, out);
    case 3:
      return format_fixed_d<3>(v, out);
    case 4:
      return format_fixed_d<4>(v, out);
    case 5:
      return format_fixed_d<5>(v, out);
    case 6:
      return format_fixed_d<6>(v, out);
    case 7:
      return format_fixed_d<7>(v, out);
    case 8:
      return format_fixed_d<8>(v, out);
    case 9:
      return format_fixed_d<9>(v, out);
    default:
      return 0;
  }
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

template <std::size_t D>
void CsvRow::fixed_each(std::span<const double> vs) noexcept {
  for (const double v : vs) {
    room(kMaxFixedChars);
    sep();
    n_ += format_fixed_d<D>(v, buf_.data() + n_);
  }
}

void CsvRow::fixed(std::span<const double> vs, int decimals) noexcept {
  switch (decimals) {
    case 3:
      fixed_each<3>(vs);
      return;
    case 6:
      fixed_each<6>(vs);
      return;
    default:
      for (const double v : vs) {
        fixed(v, decimals);
      }
  }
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
