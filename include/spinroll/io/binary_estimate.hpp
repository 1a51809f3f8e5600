// The estimate in binary (docs/formats.md section 3.5), for replays where text is not
// needed: a header naming the columns and their types, then fixed-size little-endian
// records, one per estimate row, with the same columns as the CSV estimate. Values are
// the estimator's doubles, unrounded; an empty CSV cell is a NaN.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "spinroll/io/error.hpp"
#include "spinroll/io/estimate_file.hpp"

namespace spinroll::io {

/// The file's first eight bytes; the last is the layout's version.
inline constexpr std::string_view kBinaryEstimateMagic{"SPINEST1", 8};

/// A column's type code in the header.
enum class BinaryType : std::uint8_t {
  f64 = 1,  ///< IEEE 754 binary64, little-endian
  u8 = 2,   ///< unsigned byte
};

struct BinaryColumn {
  std::string name;
  BinaryType type{BinaryType::f64};
};

[[nodiscard]] constexpr std::size_t size_of(BinaryType t) noexcept {
  return t == BinaryType::f64 ? 8 : 1;
}

/// The estimate's columns, in the CSV header's order.
[[nodiscard]] std::vector<BinaryColumn> binary_estimate_columns(bool diagnostics, bool t_sample);

/// The header: magic, header size (bytes, a multiple of 8), column count, record size,
/// then each column's type and name; zero bytes up to the header size.
void append_binary_estimate_header(std::string& out, bool diagnostics, bool t_sample);
/// One record.
void append_binary_estimate_row(std::string& out, const EstimateRow& row, bool diagnostics,
                                bool t_sample);

/// Reads a binary estimate's header and records from a descriptor (taken over and closed),
/// in constant memory.
class BinaryEstimateReader {
 public:
  BinaryEstimateReader() = default;
  ~BinaryEstimateReader();
  BinaryEstimateReader(const BinaryEstimateReader&) = delete;
  BinaryEstimateReader& operator=(const BinaryEstimateReader&) = delete;

  /// Reads and checks the header; the magic's `already_read` bytes were read from `fd`.
  [[nodiscard]] std::optional<Error> open(int fd, std::string name, std::string_view already_read);
  [[nodiscard]] const std::vector<BinaryColumn>& columns() const noexcept { return columns_; }
  [[nodiscard]] std::optional<std::size_t> find(std::string_view name) const noexcept;
  /// The next record: false at the end, or on an error (then `error` is set; a file that
  /// ends within a record is one).
  bool next(std::optional<Error>& error);
  /// A column's value in the current record (u8 columns as their value).
  [[nodiscard]] double value(std::size_t column) const noexcept;
  /// 1-based number of the current record.
  [[nodiscard]] std::size_t record() const noexcept { return record_; }
  /// An error located at the current record and `column`.
  [[nodiscard]] Error error_at(std::size_t column, std::string message) const;
  [[nodiscard]] const std::string& name() const noexcept { return name_; }

 private:
  bool fill(std::size_t bytes, std::optional<Error>& error);

  int fd_{-1};
  std::string name_;
  std::vector<BinaryColumn> columns_;
  std::vector<std::size_t> offset_;
  std::size_t record_size_{0};
  std::size_t header_size_{0};
  std::vector<char> buffer_;
  std::size_t begin_{0}, end_{0};
  const char* current_{nullptr};
  std::size_t record_{0};
  bool eof_{false};
};

}  // namespace spinroll::io
