// A streaming reader for the comma-separated files of docs/formats.md section 2: comment
// lines, a header, then rows with exactly as many cells; empty cells are "no sample".
// Memory stays constant whatever the file length; only selected columns are parsed.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "spinroll/io/error.hpp"

namespace spinroll::io {

enum class ReadStatus { row, end, error };

class CsvReader {
 public:
  /// The longest line read (bytes): a longer one is invalid data, so memory stays bounded.
  static constexpr std::size_t kMaxLineBytes = std::size_t{64} << 20;

  CsvReader() = default;
  ~CsvReader();
  CsvReader(const CsvReader&) = delete;
  CsvReader& operator=(const CsvReader&) = delete;

  /// Opens `path` ("-": standard input, named "<stdin>" in messages) and reads up to and
  /// including the header line.
  [[nodiscard]] std::optional<Error> open(const std::string& path);
  /// Takes over the open descriptor `fd` (closed by the reader), named `name` in
  /// messages, whose first bytes `already_read` were read from it already.
  [[nodiscard]] std::optional<Error> open(int fd, std::string name, std::string_view already_read);

  [[nodiscard]] const std::vector<std::string>& header() const noexcept { return header_; }
  [[nodiscard]] std::optional<std::size_t> find(std::string_view name) const noexcept;

  /// Marks a column to be parsed as a decimal number; the others are only counted.
  void select(std::size_t column);
  /// Marks a column to be kept as text (a word column): text() and present() only.
  void select_text(std::size_t column);

  /// Reads the next data row. After `error`, error() says what is wrong.
  [[nodiscard]] ReadStatus next();

  /// Values of the selected columns of the current row.
  [[nodiscard]] bool present(std::size_t column) const noexcept { return present_[column] != 0; }
  [[nodiscard]] double value(std::size_t column) const noexcept { return values_[column]; }
  /// The cell's text without surrounding blanks; valid until the next call to next().
  [[nodiscard]] std::string_view text(std::size_t column) const noexcept { return texts_[column]; }

  [[nodiscard]] const Error& error() const noexcept { return error_; }
  [[nodiscard]] const std::string& path() const noexcept { return path_; }
  /// 1-based physical line of the current row.
  [[nodiscard]] std::size_t line() const noexcept { return line_no_; }
  [[nodiscard]] std::uint64_t bytes_read() const noexcept { return bytes_total_; }

  /// An error located at the current row and `column` (0-based), for checks made by
  /// the layers above (time order, integer counts).
  [[nodiscard]] Error error_at(std::size_t column, std::string message) const;

 private:
  enum class LineStatus { line, end, error };
  LineStatus next_line(std::string_view& line);
  /// More data after begin_: the next read.
  bool refill();
  bool read_error(int err);
  bool parse_row(std::string_view line);
  /// Sets the error and returns true when `line` holds a NUL byte (binary data).
  bool has_nul(std::string_view line);
  bool fail(std::size_t column, std::string message, Error::Kind kind = Error::Kind::data);
  /// fail() for an error in the data row `line`, unless a NUL byte in it comes first.
  bool fail_row(std::string_view line, std::size_t column, std::string message);

  std::string path_;
  int fd_{-1};
  // The data, read into buffer_ (with kPadding readable bytes past its end).
  const char* data_{nullptr};
  std::vector<char> buffer_;
  std::size_t begin_{0};  // start of unread data in data_
  std::size_t end_{0};    // end of valid data in data_
  bool eof_{false};
  std::uint64_t bytes_total_{0};
  std::size_t line_no_{0};

  std::vector<std::string> header_;
  std::vector<std::uint8_t> selected_;
  std::size_t tail_{0};  // one past the last selected column: the rest are only counted
  std::vector<std::uint8_t> present_;
  std::vector<double> values_;
  std::vector<std::string_view> texts_;
  Error error_;
};

/// Opens `path` for reading ("-": a copy of standard input's descriptor) into `fd`.
[[nodiscard]] std::optional<Error> open_input(const std::string& path, int& fd);
/// The name of `path` in messages ("<stdin>" for "-").
[[nodiscard]] std::string input_name(const std::string& path);

/// Parses one cell as a decimal number per docs/formats.md section 2 (optional sign, digits,
/// optional fraction and exponent, spaces or tabs around). Returns nothing for an empty
/// cell; sets `bad` when the cell holds anything else (hexadecimal, nan, inf, text,
/// or a value outside the range of double).
[[nodiscard]] std::optional<double> parse_number(std::string_view cell, bool& bad) noexcept;

/// Whether a cell that parse_number() rejected is a well-formed decimal number whose
/// magnitude exceeds the range of double (1e400): out of range rather than not a number.
[[nodiscard]] bool number_out_of_range(std::string_view cell) noexcept;

/// The message for a cell parse_number() rejected: out of range, or not a decimal number.
[[nodiscard]] std::string bad_number_message(std::string_view cell);

}  // namespace spinroll::io
