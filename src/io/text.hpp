// Small text helpers shared by the readers of src/io (not part of the installed API).
#pragma once

#include <string_view>

namespace spinroll::io::detail {

/// A space or a tab: what the readers trim around a cell, a key or a unit.
constexpr bool is_blank(char c) noexcept {
  return c == ' ' || c == '\t';
}

/// `s` without leading and trailing blanks.
constexpr std::string_view trim(std::string_view s) noexcept {
  while (!s.empty() && is_blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_blank(s.back())) s.remove_suffix(1);
  return s;
}

}  // namespace spinroll::io::detail
