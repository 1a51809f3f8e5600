// Errors reported by readers: where (file, line, column) and what is wrong.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace spinroll::io {

struct Error {
  enum class Kind {
    data,  ///< the input is invalid (exit status 3)
    io,    ///< the file could not be opened, read or written (exit status 1)
  };
  Kind kind{Kind::data};
  std::string file;
  std::size_t line{0};      ///< 1-based physical line, 0 when not tied to a line
  std::size_t column{0};    ///< 1-based column position, 0 when not tied to a column
  std::string column_name;  ///< header name of that column, when known
  std::string message;

  /// "file:line:column (name): message", leaving out the parts that are unknown.
  [[nodiscard]] std::string to_string() const;
};

/// A printable rendering of a bad cell (or any text from the input) for messages, quoted:
/// at most `max_chars` characters, then "...", control and non-ASCII bytes as \xNN.
[[nodiscard]] std::string quote_cell(std::string_view cell, std::size_t max_chars = 32);

/// An I/O error on `path`: "`what`: " and the system's reason for the errno `err` (a full
/// device said in plain words).
[[nodiscard]] Error io_error(const std::string& path, const std::string& what, int err);

}  // namespace spinroll::io
