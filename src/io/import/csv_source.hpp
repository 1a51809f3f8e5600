// Internal: the records of a logger's CSV file (docs/import.md), one line at a time.
//
// Its own tokenizer rather than io::CsvReader, which reads the sensor-log contract only:
// a logger's file has its delimiter (',', ';', '|', tab), its comment prefix (or none), a
// preamble of skip_lines, perhaps no header, header names that may repeat where they are
// not mapped, and "nan" cells; its messages name the map's sections.
#pragma once

#include <cstddef>
#include <istream>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "io/import/record.hpp"

namespace spinroll::io::detail {

class CsvSource {
 public:
  /// `in`, `map` and `error` must outlive the source; `path` names the file in messages.
  CsvSource(std::istream& in, const std::string& path, const ImportMap& map, Error& error)
      : in_(in), path_(path), map_(map), error_(error) {}

  /// Reads the skipped lines and the header (if any) and finds the mapped columns.
  [[nodiscard]] std::optional<Error> open();
  /// The next record's raw values, one per slot (record.hpp). `any_rows`: a record was
  /// read before (at the end of a file without any, the end is an error).
  [[nodiscard]] ReadStatus next(bool any_rows, std::vector<RawValue>& raw);
  /// An error at the current line, in the cell of `slot`.
  ReadStatus fail_slot(std::size_t slot, const std::string& message);

 private:
  enum class Line { text, end, error };

  Line next_line();
  [[nodiscard]] bool skipped(std::string_view text) const;
  void split_line();
  /// At the current line (column 0: the whole line).
  ReadStatus fail_line(std::size_t column, std::string message);
  [[nodiscard]] std::string map_where(const RawField& f) const;

  std::istream& in_;
  const std::string& path_;
  const ImportMap& map_;
  Error& error_;

  std::size_t line_no_{0};
  std::vector<std::string> header_;
  std::size_t cells_{0};         // cells per row: the header's, else the first row's
  std::vector<std::size_t> at_;  // slot -> 0-based cell
  std::string line_;
  std::vector<std::string_view> split_;
};

}  // namespace spinroll::io::detail
