#include "spinroll/io/error.hpp"

#include <cerrno>
#include <cstring>

namespace spinroll::io {

Error io_error(const std::string& path, const std::string& what, int err) {
  Error e;
  e.kind = Error::Kind::io;
  e.file = path;
  e.message = what + ": " + std::strerror(err);
  if (err == ENOSPC) e.message = what + ": no space left on the device";
  return e;
}

std::string Error::to_string() const {
  std::string s = file.empty() ? std::string("<input>") : file;
  if (line > 0) {
    s += ':' + std::to_string(line);
    if (column > 0) s += ':' + std::to_string(column);
  }
  if (!column_name.empty()) s += " (column " + column_name + ')';
  s += ": ";
  s += message;
  return s;
}

std::string quote_cell(std::string_view cell, std::size_t max_chars) {
  std::string s = "'";
  std::size_t n = 0;
  for (const char ch : cell) {
    if (++n > max_chars) {
      s += "...";
      break;
    }
    const auto u = static_cast<unsigned char>(ch);
    if (u >= 0x20 && u < 0x7f) {
      s += ch;
    } else {
      static constexpr char hex[] = "0123456789abcdef";
      s += "\\x";
      s += hex[u >> 4];
      s += hex[u & 0xf];
    }
  }
  return s + "'";
}

}  // namespace spinroll::io
