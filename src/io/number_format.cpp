#include "spinroll/io/number_format.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <utility>

namespace spinroll::io {
namespace {
constexpr std::array<double, 16> kPow10 = {1e0, 1e1, 1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                           1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15};

// The same powers as integers, for splitting a count of 10^-decimals.
constexpr std::array<std::uint64_t, 16> kPow10Int = [] {
  std::array<std::uint64_t, 16> t{};
  std::uint64_t p = 1;
  for (auto& x : t) {
    x = p;
    p *= 10;
  }
  return t;
}();

// "00" "01" ... "99": two digits per table lookup.
constexpr std::array<char, 200> kDigitPairs = [] {
  std::array<char, 200> t{};
  for (int i = 0; i < 100; ++i) {
    t[static_cast<std::size_t>(2 * i)] = static_cast<char>('0' + i / 10);
    t[static_cast<std::size_t>(2 * i + 1)] = static_cast<char>('0' + i % 10);
  }
  return t;
}();

// Writes all decimal digits of u (one "0" for zero) so that they end at `end`.
char* write_digits(std::uint64_t u, char* end) noexcept {
  char* p = end;
  while (u >= 100) {
    p -= 2;
    std::memcpy(p, &kDigitPairs[static_cast<std::size_t>(u % 100) * 2], 2);
    u /= 100;
  }
  if (u >= 10) {
    p -= 2;
    std::memcpy(p, &kDigitPairs[static_cast<std::size_t>(u) * 2], 2);
  } else {
    *--p = static_cast<char>('0' + u);
  }
  return p;
}

char* shortest(char* p, double v) noexcept {
  return std::to_chars(p, p + 32, v).ptr;
}

// Writes the `Count` (<= 8) last digits of u < 10^8, zeros in front, ending at `end`,
// in 32-bit arithmetic.
template <int Count>
char* write_low_digits(std::uint32_t u, char* end) noexcept {
  char* p = end;
  if constexpr (Count >= 2) {
    for (int c = Count; c >= 2; c -= 2) {
      p -= 2;
      std::memcpy(p, &kDigitPairs[static_cast<std::size_t>(u % 100) * 2], 2);
      u /= 100;
    }
  }
  if constexpr (Count % 2 == 1) *--p = static_cast<char>('0' + u % 10);
  return p;
}

// The D digits of a fraction f < 10^D, ending at `end`.
template <int D>
char* write_fraction(std::uint64_t f, char* end) noexcept {
  if constexpr (D <= 8) {
    return write_low_digits<D>(static_cast<std::uint32_t>(f), end);
  } else {
    char* p = write_low_digits<8>(static_cast<std::uint32_t>(f % 100000000), end);
    return write_fraction<D - 8>(f / 100000000, p);
  }
}

// The value is rounded once, to an integer count of 10^-decimals (half away from
// zero), and that integer is written with the point inserted, in place (no copy: a copy
// of bytes just stored in small pieces waits for them). The number
// of decimals is a template parameter so that the divisions are by constants.
template <int D>
char* format_fixed_n(char* out, double v) noexcept {
  constexpr std::uint64_t unit = kPow10Int[D];
  const double scaled = v * kPow10[D];
  if (!(std::fabs(scaled) < 9.0e18)) return shortest(out, v);
  // Rounded half away from zero (std::llround): the truncation and the remainder
  // scaled - trunc(scaled) are both exact.
  std::int64_t n = static_cast<std::int64_t>(scaled);
  const double rest = scaled - static_cast<double>(n);
  n += static_cast<std::int64_t>(rest >= 0.5) - static_cast<std::int64_t>(rest <= -0.5);
  if (n == 0) {
    *out = '0';
    return out + 1;
  }
  const std::uint64_t u = n < 0 ? 0 - static_cast<std::uint64_t>(n) : static_cast<std::uint64_t>(n);
  // Written in place, left to right in position: the sign, the integer part's digits
  // (counted first), the point and the fraction, whose trailing zeros are then dropped.
  *out = '-';
  char* p = out + (n < 0 ? 1 : 0);
  const std::uint64_t whole = u / unit;
  int digits = 1;
  for (std::uint64_t w = whole; w >= 10; w /= 10) ++digits;
  char* const point = p + digits;
  write_digits(whole, point);
  if constexpr (D == 0) {
    return point;
  } else {
    char* end = point + 1 + D;
    write_fraction<D>(u % unit, end);
    *point = '.';  // stops the trimming
    while (end[-1] == '0') --end;
    return end == point + 1 ? point : end;
  }
}

template <std::size_t... D>
constexpr auto make_fixed_table(std::index_sequence<D...>) {
  return std::array<char* (*)(char*, double) noexcept, sizeof...(D)>{
      &format_fixed_n<static_cast<int>(D)>...};
}
constexpr auto kFixed = make_fixed_table(std::make_index_sequence<16>{});

}  // namespace

char* format_shortest(char* out, double v) noexcept {
  return shortest(out, v);
}

void append_shortest(std::string& out, double v) {
  char buf[32];
  out.append(buf, shortest(buf, v));
}

char* format_fixed(char* out, double v, int decimals) noexcept {
  return kFixed[static_cast<std::size_t>(std::clamp(decimals, 0, 15))](out, v);
}

void append_fixed(std::string& out, double v, int decimals) {
  char buf[kMaxNumberChars];
  out.append(buf, format_fixed(buf, v, decimals));
}

std::string json_quoted(std::string_view s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += c;
    }
  }
  return out + '"';
}

}  // namespace spinroll::io
