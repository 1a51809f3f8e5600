// Fast, locale-free number formatting for the CSV writers.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace spinroll::io {

/// The most characters one number takes in either format.
inline constexpr std::size_t kMaxNumberChars = 40;

/// The formatters below write at `out` (room for kMaxNumberChars) and return the end.
char* format_shortest(char* out, double v) noexcept;
char* format_fixed(char* out, double v, int decimals) noexcept;

/// Shortest text that reads back as exactly `v` (std::to_chars).
void append_shortest(std::string& out, double v);
/// `v` with at most `decimals` (0-15) decimals, trailing zeros dropped; values too large
/// for that fall back to the shortest round-trip form.
void append_fixed(std::string& out, double v, int decimals);

/// `s` as a JSON string: quoted, with quotes, backslashes and control characters escaped.
[[nodiscard]] std::string json_quoted(std::string_view s);

}  // namespace spinroll::io
