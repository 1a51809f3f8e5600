#include "io/import/csv_source.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>

#include "io/text.hpp"

namespace spinroll::io::detail {
namespace {

bool is_nan_text(std::string_view s) noexcept {
  if (!s.empty() && (s.front() == '-' || s.front() == '+')) s.remove_prefix(1);
  if (s.size() != 3) return false;
  const auto lower = [](char c) { return static_cast<char>(c >= 'A' && c <= 'Z' ? c + 32 : c); };
  return lower(s[0]) == 'n' && lower(s[1]) == 'a' && lower(s[2]) == 'n';
}

std::string_view delimiter_name(char d) {
  switch (d) {
    case '\t':
      return "tab";
    case ';':
      return "';'";
    case '|':
      return "'|'";
    default:
      return "','";
  }
}

}  // namespace

ReadStatus CsvSource::fail_line(std::size_t column, std::string message) {
  fail_file(error_, path_, std::move(message));
  error_.line = line_no_;
  error_.column = column;
  if (column > 0 && column <= header_.size()) error_.column_name = header_[column - 1];
  return ReadStatus::error;
}

ReadStatus CsvSource::fail_slot(std::size_t slot, const std::string& message) {
  return fail_line(at_[slot] + 1, slot_field(map_, slot).map_key + ": " + message);
}

std::string CsvSource::map_where(const RawField& f) const {
  return "[" + f.map_key + "] in " + map_.path +
         (f.map_line > 0 ? ":" + std::to_string(f.map_line) : "");
}

CsvSource::Line CsvSource::next_line() {
  // A line is read up to a bounded length (memory stays bounded on any input).
  line_.clear();
  std::streambuf* const buf = in_.rdbuf();
  bool any = false;
  for (;;) {
    const int c = buf->sbumpc();
    if (c == std::char_traits<char>::eof()) break;
    any = true;
    if (c == '\n') break;
    if (line_.size() >= CsvReader::kMaxLineBytes) {
      fail_file(error_, path_,
                "line longer than " + std::to_string(CsvReader::kMaxLineBytes >> 20) +
                    " MiB: not the logger's CSV (it starts " +
                    quote_cell(std::string_view(line_).substr(0, 32)) + ")");
      error_.line = line_no_ + 1;
      return Line::error;
    }
    line_.push_back(static_cast<char>(c));
  }
  if (!any) {
    if (in_.bad()) {
      fail_file(error_, path_, std::string("read error: ") + std::strerror(errno), Error::Kind::io);
      error_.line = line_no_ + 1;
      return Line::error;
    }
    return Line::end;
  }
  ++line_no_;
  if (!line_.empty() && line_.back() == '\r') line_.pop_back();
  if (line_no_ == 1 && line_.size() >= 3 && std::memcmp(line_.data(), "\xEF\xBB\xBF", 3) == 0)
    line_.erase(0, 3);  // UTF-8 byte order mark
  return Line::text;
}

bool CsvSource::skipped(std::string_view text) const {
  const std::string_view s = trim(text);
  if (s.empty()) return true;
  const std::string& c = map_.comment;
  return !c.empty() && s.substr(0, c.size()) == c;
}

void CsvSource::split_line() {
  split_.clear();
  const std::string_view s(line_);
  std::size_t pos = 0;
  for (;;) {
    const std::size_t d = s.find(map_.delimiter, pos);
    if (d == std::string_view::npos) {
      split_.push_back(s.substr(pos));
      return;
    }
    split_.push_back(s.substr(pos, d - pos));
    pos = d + 1;
  }
}

std::optional<Error> CsvSource::open() {
  for (std::size_t i = 0; i < map_.skip_lines; ++i) {
    const Line l = next_line();
    if (l == Line::error) return error_;
    if (l == Line::end) {
      fail_file(error_, path_,
                "the file ends within the " + std::to_string(map_.skip_lines) +
                    " lines that input.skip_lines skips");
      return error_;
    }
  }
  at_.assign(1 + map_.columns.size(), 0);
  if (!map_.header) {
    for (std::size_t slot = 0; slot < at_.size(); ++slot)
      at_[slot] = slot_field(map_, slot).column - 1;
    return std::nullopt;
  }
  for (;;) {
    const Line l = next_line();
    if (l == Line::error) return error_;
    if (l == Line::end) {
      fail_file(error_, path_, "no header line");
      error_.line = line_no_ + 1;
      return error_;
    }
    if (!skipped(line_)) break;
  }
  split_line();
  for (const std::string_view name : split_) header_.emplace_back(trim(name));
  cells_ = header_.size();
  for (std::size_t slot = 0; slot < at_.size(); ++slot) {
    const RawField& f = slot_field(map_, slot);
    if (f.name.empty()) {
      if (f.column > cells_) {
        fail_line(0, "column " + std::to_string(f.column) + " of " + map_where(f) +
                         " is past the header's " + std::to_string(cells_) + " columns (" +
                         std::string(delimiter_name(map_.delimiter)) + "-separated)");
        return error_;
      }
      at_[slot] = f.column - 1;
      continue;
    }
    std::size_t found = cells_;
    for (std::size_t i = 0; i < cells_; ++i) {
      if (header_[i] != f.name) continue;
      if (found != cells_) {
        fail_line(i + 1, "the header names '" + f.name + "' (of " + map_where(f) +
                             ") twice: columns " + std::to_string(found + 1) + " and " +
                             std::to_string(i + 1));
        return error_;
      }
      found = i;
    }
    if (found == cells_) {
      fail_line(0, "no column '" + f.name + "' (of " + map_where(f) + ") in the header (" +
                       std::string(delimiter_name(map_.delimiter)) + "-separated, " +
                       std::to_string(cells_) + " columns)");
      return error_;
    }
    at_[slot] = found;
  }
  return std::nullopt;
}

ReadStatus CsvSource::next(bool any_rows, std::vector<RawValue>& raw) {
  for (;;) {
    const Line l = next_line();
    if (l == Line::error) return ReadStatus::error;
    if (l == Line::end) {
      if (any_rows) return ReadStatus::end;
      fail_file(error_, path_, "no data rows");
      error_.line = line_no_ + 1;
      return ReadStatus::error;
    }
    if (!skipped(line_)) break;
  }
  split_line();
  if (cells_ == 0) {  // no header: the first row sets the width
    cells_ = split_.size();
    for (std::size_t slot = 0; slot < at_.size(); ++slot) {
      if (at_[slot] < cells_) continue;
      const RawField& f = slot_field(map_, slot);
      return fail_line(0, "column " + std::to_string(f.column) + " of " + map_where(f) +
                              " is past the row's " + std::to_string(cells_) + " cells (" +
                              std::string(delimiter_name(map_.delimiter)) + "-separated)");
    }
  }
  if (split_.size() < cells_)
    return fail_line(split_.size() + 1,
                     "truncated row: " + std::to_string(split_.size()) + " cells, " +
                         (map_.header ? "the header has " : "the first row has ") +
                         std::to_string(cells_));
  if (split_.size() > cells_)
    return fail_line(cells_ + 1, "too many cells: " + std::to_string(split_.size()) + ", " +
                                     (map_.header ? "the header has " : "the first row has ") +
                                     std::to_string(cells_));
  for (std::size_t slot = 0; slot < at_.size(); ++slot) {
    const std::string_view cell = trim(split_[at_[slot]]);
    RawValue& v = raw[slot];
    v.present = !cell.empty();
    if (!v.present) continue;
    if (is_nan_text(cell)) {
      v.v = std::nan("");
      continue;
    }
    bool bad = false;
    const std::optional<double> x = parse_number(cell, bad);
    if (bad) return fail_slot(slot, bad_number_message(cell));
    v.v = *x;
  }
  return ReadStatus::row;
}

}  // namespace spinroll::io::detail
