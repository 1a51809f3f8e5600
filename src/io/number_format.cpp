#include "spinroll/io/number_format.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>

namespace spinroll::io {
namespace {
constexpr std::array<double, 16> kPow10 = {1e0, 1e1, 1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                           1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15};
}

void append_shortest(std::string& out, double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

void append_fixed(std::string& out, double v, int decimals) {
  if (decimals < 0) decimals = 0;
  if (decimals > 15) decimals = 15;
  const double scaled = v * kPow10[static_cast<std::size_t>(decimals)];
  if (!std::isfinite(scaled) || std::fabs(scaled) >= 9.0e18) {
    append_shortest(out, v);
    return;
  }
  std::int64_t n = std::llround(scaled);
  if (n == 0) {
    out += '0';
    return;
  }
  if (n < 0) {
    out += '-';
    n = -n;
  }
  char digits[24];
  int len = 0;
  while (n > 0) {
    digits[len++] = static_cast<char>('0' + n % 10);
    n /= 10;
  }
  // Drop trailing zeros of the fraction.
  int first = 0;
  int frac = decimals;
  while (frac > 0 && first < len && digits[first] == '0') {
    ++first;
    --frac;
  }
  // Integer part.
  if (len - first <= frac) {
    out += '0';
  } else {
    for (int i = len - 1; i >= first + frac; --i) out += digits[i];
  }
  if (frac > 0) {
    out += '.';
    for (int i = first + frac - 1; i >= first; --i) out += i < len ? digits[i] : '0';
  }
}

}  // namespace spinroll::io
