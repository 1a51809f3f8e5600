#include "spinroll/io/csv_reader.hpp"

#include <fast_float/fast_float.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <unordered_set>

namespace spinroll::io {
namespace {

constexpr std::size_t kChunk = std::size_t{1} << 20;

constexpr bool is_blank(char c) noexcept { return c == ' ' || c == '\t'; }

std::string_view trim(std::string_view s) noexcept {
  while (!s.empty() && is_blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_blank(s.back())) s.remove_suffix(1);
  return s;
}

bool is_comment_or_blank(std::string_view line) noexcept {
  const std::string_view s = trim(line);
  return s.empty() || s.front() == '#';
}

// A printable rendering of a bad cell for messages: at most 32 characters, control
// and non-ASCII bytes as \xNN.
std::string quote(std::string_view cell) {
  std::string s = "'";
  std::size_t n = 0;
  for (const char ch : cell) {
    if (++n > 32) {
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

}  // namespace

std::optional<double> parse_number(std::string_view cell, bool& bad) noexcept {
  bad = false;
  std::string_view s = trim(cell);
  if (s.empty()) return std::nullopt;
  bool negative = false;
  if (s.front() == '+' || s.front() == '-') {
    negative = s.front() == '-';
    s.remove_prefix(1);
  }
  const bool starts_ok =
      !s.empty() && ((s.front() >= '0' && s.front() <= '9') ||
                     (s.front() == '.' && s.size() > 1 && s[1] >= '0' && s[1] <= '9'));
  if (!starts_ok) {
    bad = true;
    return std::nullopt;
  }
  double v = 0.0;
  const auto r = fast_float::from_chars(s.data(), s.data() + s.size(), v,
                                        fast_float::chars_format::general);
  if (r.ec != std::errc() || r.ptr != s.data() + s.size() || !std::isfinite(v)) {
    bad = true;
    return std::nullopt;
  }
  return negative ? -v : v;
}

CsvReader::~CsvReader() {
  if (fd_ >= 0) ::close(fd_);
}

std::optional<std::size_t> CsvReader::find(std::string_view name) const noexcept {
  for (std::size_t i = 0; i < header_.size(); ++i)
    if (header_[i] == name) return i;
  return std::nullopt;
}

void CsvReader::select(std::size_t column) {
  if (column < selected_.size()) selected_[column] = 1;
}

Error CsvReader::error_at(std::size_t column, std::string message) const {
  Error e;
  e.kind = Error::Kind::data;
  e.file = path_;
  e.line = line_no_;
  e.column = column + 1;
  if (column < header_.size()) e.column_name = header_[column];
  e.message = std::move(message);
  return e;
}

bool CsvReader::fail(std::size_t column, std::string message, Error::Kind kind) {
  error_ = error_at(column, std::move(message));
  error_.kind = kind;
  if (column >= header_.size()) error_.column_name.clear();
  return false;
}

std::optional<Error> CsvReader::open(const std::string& path) {
  path_ = path;
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) {
    Error e;
    e.kind = Error::Kind::io;
    e.file = path;
    e.message = std::string("cannot open: ") + std::strerror(errno);
    return e;
  }
  buffer_.resize(kChunk);

  std::string_view line;
  for (;;) {
    switch (next_line(line)) {
      case LineStatus::error:
        return error_;
      case LineStatus::end: {
        Error e;
        e.file = path_;
        e.line = line_no_ + 1;
        e.column = 1;
        e.message = line_no_ == 0 ? "the file is empty: no header" : "no header line";
        return e;
      }
      case LineStatus::line:
        break;
    }
    if (line_no_ == 1 && line.size() >= 3 && std::memcmp(line.data(), "\xEF\xBB\xBF", 3) == 0)
      line.remove_prefix(3);  // UTF-8 byte order mark
    if (!is_comment_or_blank(line)) break;
  }

  std::unordered_set<std::string_view> seen;
  std::size_t pos = 0;
  for (std::size_t col = 0;; ++col) {
    const std::size_t comma = line.find(',', pos);
    const std::string_view name =
        trim(line.substr(pos, comma == std::string_view::npos ? std::string_view::npos : comma - pos));
    if (name.empty()) {
      fail(col, "empty column name in the header");
      return error_;
    }
    for (const char ch : name) {
      const auto u = static_cast<unsigned char>(ch);
      if (u < 0x20 || u == 0x7f) {
        fail(col, "the header is not text: column name " + quote(name));
        return error_;
      }
    }
    header_.emplace_back(name);
    if (comma == std::string_view::npos) break;
    pos = comma + 1;
  }
  for (std::size_t col = 0; col < header_.size(); ++col) {
    if (!seen.insert(header_[col]).second) {
      fail(col, "duplicate column name '" + header_[col] + "' in the header");
      return error_;
    }
  }
  selected_.assign(header_.size(), 0);
  present_.assign(header_.size(), 0);
  values_.assign(header_.size(), 0.0);
  texts_.assign(header_.size(), std::string_view());
  return std::nullopt;
}

CsvReader::LineStatus CsvReader::next_line(std::string_view& line) {
  for (;;) {
    const char* data = buffer_.data();
    const void* nl = std::memchr(data + begin_, '\n', end_ - begin_);
    if (nl != nullptr || (eof_ && begin_ < end_)) {
      const std::size_t stop =
          nl != nullptr ? static_cast<std::size_t>(static_cast<const char*>(nl) - data) : end_;
      line = std::string_view(data + begin_, stop - begin_);
      begin_ = nl != nullptr ? stop + 1 : end_;
      ++line_no_;
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      if (const void* nul = std::memchr(line.data(), '\0', line.size())) {
        const auto at = static_cast<std::size_t>(static_cast<const char*>(nul) - line.data());
        error_ = Error{};
        error_.file = path_;
        error_.line = line_no_;
        error_.column = 1 + static_cast<std::size_t>(std::count(line.begin(), line.begin() + static_cast<std::ptrdiff_t>(at), ','));
        if (error_.column <= header_.size()) error_.column_name = header_[error_.column - 1];
        error_.message = "binary data (a NUL byte) where text is expected";
        return LineStatus::error;
      }
      return LineStatus::line;
    }
    if (eof_) return LineStatus::end;
    // Move the partial line to the front, grow when one line fills the buffer, read more.
    if (begin_ > 0) {
      std::memmove(buffer_.data(), buffer_.data() + begin_, end_ - begin_);
      end_ -= begin_;
      begin_ = 0;
    }
    if (end_ == buffer_.size()) buffer_.resize(buffer_.size() * 2);
    ssize_t n;
    do {
      n = ::read(fd_, buffer_.data() + end_, buffer_.size() - end_);
    } while (n < 0 && errno == EINTR);
    if (n < 0) {
      error_ = Error{};
      error_.kind = Error::Kind::io;
      error_.file = path_;
      error_.line = line_no_ + 1;
      error_.message = std::string("read error: ") + std::strerror(errno);
      return LineStatus::error;
    }
    if (n == 0) eof_ = true;
    end_ += static_cast<std::size_t>(n);
    bytes_total_ += static_cast<std::uint64_t>(n);
  }
}

ReadStatus CsvReader::next() {
  std::string_view line;
  for (;;) {
    switch (next_line(line)) {
      case LineStatus::error: return ReadStatus::error;
      case LineStatus::end: return ReadStatus::end;
      case LineStatus::line: break;
    }
    if (!line.empty() && line.front() == '#') continue;
    if (is_comment_or_blank(line)) continue;
    return parse_row(line) ? ReadStatus::row : ReadStatus::error;
  }
}

bool CsvReader::parse_row(std::string_view line) {
  const std::size_t n = header_.size();
  const char* p = line.data();
  const char* const end = p + line.size();
  for (std::size_t col = 0; col < n; ++col) {
    const char* comma = static_cast<const char*>(std::memchr(p, ',', static_cast<std::size_t>(end - p)));
    const char* stop = comma != nullptr ? comma : end;
    if (comma == nullptr && col + 1 < n) {
      return fail(col + 1, "truncated row: " + std::to_string(col + 1) + " cells, the header has " +
                               std::to_string(n));
    }
    if (selected_[col] != 0) {
      bool bad = false;
      const std::string_view cell(p, static_cast<std::size_t>(stop - p));
      const std::optional<double> v = parse_number(cell, bad);
      if (bad) return fail(col, "not a decimal number: " + quote(cell));
      present_[col] = v.has_value() ? 1 : 0;
      values_[col] = v.value_or(0.0);
      texts_[col] = trim(cell);
    }
    p = stop + 1;
    if (comma != nullptr && col + 1 == n) {
      const std::size_t cells = n + 1 + static_cast<std::size_t>(std::count(p, end, ','));
      return fail(n, "too many cells: " + std::to_string(cells) + ", the header has " +
                         std::to_string(n));
    }
  }
  return true;
}

}  // namespace spinroll::io
