#include "spinroll/io/number_text.hpp"

#include <cstddef>
#include <cstdio>

namespace spinroll::io {
namespace {

// What `print(buffer, size)` (an snprintf with a literal format) writes, at any length.
template <typename Print>
std::string printed(Print print) {
  char buf[64];
  const int n = print(buf, sizeof buf);
  if (n < 0) return {};
  const auto length = static_cast<std::size_t>(n);
  if (length < sizeof buf) return std::string(buf, length);
  std::string s(length, '\0');
  print(s.data(), length + 1);
  return s;
}

}  // namespace

std::string fixed_text(double v, int decimals) {
  std::string s = printed(
      [&](char* out, std::size_t size) { return std::snprintf(out, size, "%.*f", decimals, v); });
  if (s[0] == '-' && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);
  return s;
}

std::string significant_text(double v, int digits) {
  return printed(
      [&](char* out, std::size_t size) { return std::snprintf(out, size, "%.*g", digits, v); });
}

std::string exponent_text(double v, int decimals) {
  return printed(
      [&](char* out, std::size_t size) { return std::snprintf(out, size, "%+.*e", decimals, v); });
}

}  // namespace spinroll::io
