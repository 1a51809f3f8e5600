// Fast, locale-free number formatting for the CSV writers.
#pragma once

#include <string>

namespace spinroll::io {

/// Shortest text that reads back as exactly `v` (std::to_chars).
void append_shortest(std::string& out, double v);
/// `v` with at most `decimals` (0-15) decimals, trailing zeros dropped; values too large
/// for that fall back to the shortest round-trip form.
void append_fixed(std::string& out, double v, int decimals);

}  // namespace spinroll::io
