#include "spinroll/io/csv_reader.hpp"

#include <fast_float/fast_float.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <unordered_set>

#include "io/text.hpp"

namespace spinroll::io {
namespace {

constexpr std::size_t kChunk = std::size_t{1} << 20;
// Bytes past its data that the buffer keeps readable, so that
// count_cells() can load whole words.
constexpr std::size_t kPadding = 8;

using detail::is_blank;
using detail::trim;

bool is_comment_or_blank(std::string_view line) noexcept {
  const std::string_view s = trim(line);
  return s.empty() || s.front() == '#';
}

constexpr bool is_digit(char c) noexcept {
  return c >= '0' && c <= '9';
}

constexpr std::array<double, 23> kPow10 = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                           1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                           1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

// Eight ASCII digits at once, in a word loaded little-endian (the technique of
// fast_float and simdjson): whether all eight bytes are digits, and their value.
constexpr bool is_eight_digits(std::uint64_t w) noexcept {
  return ((w & 0xF0F0F0F0F0F0F0F0ull) |
          (((w + 0x0606060606060606ull) & 0xF0F0F0F0F0F0F0F0ull) >> 4)) == 0x3333333333333333ull;
}

constexpr std::uint64_t eight_digits_value(std::uint64_t w) noexcept {
  w -= 0x3030303030303030ull;
  w = w * 10 + (w >> 8);  // pairs of digits, in every other byte
  constexpr std::uint64_t kMask = 0x000000FF000000FFull;
  constexpr std::uint64_t kMul1 = 100 + (std::uint64_t{1000000} << 32);
  constexpr std::uint64_t kMul2 = 1 + (std::uint64_t{10000} << 32);
  return (((w & kMask) * kMul1) + (((w >> 16) & kMask) * kMul2)) >> 32;
}

// Appends the digits at p to m (wrapping past 19 digits: the caller counts them).
const char* read_digits(const char* p, const char* end, std::uint64_t& m) noexcept {
  if constexpr (std::endian::native == std::endian::little) {
    while (end - p >= 8) {
      std::uint64_t w;
      std::memcpy(&w, p, 8);
      if (!is_eight_digits(w)) break;
      m = m * 100000000 + eight_digits_value(w);
      p += 8;
    }
  }
  while (p != end && is_digit(*p)) m = m * 10 + static_cast<unsigned>(*p++ - '0');
  return p;
}

// The fast path of a number cell, for the form loggers write: an optional sign, digits,
// an optional '.' and more digits, nothing else up to the next comma or the line's end.
// Such a cell of at most 19 digits whose digits, read as one integer m, satisfy
// m <= 2^53, with d <= 22 decimals, is m / 10^d: m and 10^d are exact doubles and one
// IEEE division rounds correctly, so this is the value parse_number() (fast_float's
// Clinger path) gives. A cell of that form beyond those bounds (a time stamp of 17
// significant digits, say) goes to fast_float directly, as parse_number() would send it
// after finding no blank and no other sign. An empty cell is one too (no value). Returns
// the end of the cell, or nullptr when the cell needs parse_number(): blanks, an exponent,
// anything invalid.
const char* parse_plain_decimal(const char* p, const char* end, double& value) noexcept {
  if (p == end || *p == ',') return p;  // empty
  // Signs are random in sensor data: no branch on them.
  const bool negative = *p == '-';
  p += (negative || *p == '+') ? 1 : 0;
  const char* const first = p;
  std::uint64_t m = 0;
  while (p != end && is_digit(*p)) m = m * 10 + static_cast<unsigned>(*p++ - '0');
  if (p == first) return nullptr;  // no digit before the point: '.5', '-', text
  std::ptrdiff_t decimals = 0;
  if (p != end && *p == '.') {
    const char* const point = ++p;
    p = read_digits(p, end, m);
    decimals = p - point;
    if (decimals == 0) return nullptr;  // '1.'
  }
  if (p != end && *p != ',') return nullptr;
  // 19 digits cannot wrap m around; the bounds are those of the exact division.
  double v = 0.0;
  if ((p - first) - (decimals > 0 ? 1 : 0) > 19 || m > (std::uint64_t{1} << 53) || decimals > 22) {
    const auto r = fast_float::from_chars(first, p, v, fast_float::chars_format::general);
    if (r.ec != std::errc() || r.ptr != p || !std::isfinite(v)) return nullptr;
  } else {
    v = static_cast<double>(m) / kPow10[static_cast<std::size_t>(decimals)];
  }
  // v >= 0: setting the sign bit negates it (-0 included).
  value = std::bit_cast<double>(std::bit_cast<std::uint64_t>(v) |
                                (static_cast<std::uint64_t>(negative) << 63));
  return p;
}

// Counts the commas in [p, end) and tells whether a NUL byte is among the bytes, eight
// bytes at a time: the cells after the last selected one are only counted. Reads up to
// seven bytes past `end`: the reader's buffer has that padding.
struct CellCount {
  std::size_t commas{0};
  bool nul{false};
};

CellCount count_cells(const char* p, const char* end) noexcept {
  constexpr std::uint64_t kLow7 = 0x7f7f7f7f7f7f7f7full;
  constexpr std::uint64_t kOnes = 0x0101010101010101ull;
  // The high bit of each zero byte of w, exactly (no carry crosses a byte).
  const auto zero_bytes = [](std::uint64_t w) noexcept {
    return ~(((w & kLow7) + kLow7) | w | kLow7);
  };
  CellCount c;
  std::uint64_t nul = 0;
  for (; end - p >= 8; p += 8) {
    std::uint64_t w;
    std::memcpy(&w, p, 8);
    // One bit per comma at bit 7 of its byte: the product sums the bytes into the top one.
    c.commas += static_cast<std::size_t>(((zero_bytes(w ^ (kOnes * ',')) >> 7) * kOnes) >> 56);
    nul |= zero_bytes(w);
  }
  if (p != end) {
    if constexpr (std::endian::native == std::endian::little) {
      // The last 1 to 7 bytes as one word, the bytes past `end` (in the buffer's padding)
      // replaced by 0xff, which is neither a comma nor a NUL.
      std::uint64_t w;
      std::memcpy(&w, p, 8);
      const std::uint64_t keep = ~std::uint64_t{0} >> (8 * (8 - (end - p)));
      w = (w & keep) | ~keep;
      c.commas += static_cast<std::size_t>(((zero_bytes(w ^ (kOnes * ',')) >> 7) * kOnes) >> 56);
      nul |= zero_bytes(w);
    } else {
      for (; p != end; ++p) {
        c.commas += *p == ',' ? 1 : 0;
        nul |= *p == '\0' ? 1 : 0;
      }
    }
  }
  c.nul = nul != 0;
  return c;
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
  const auto r =
      fast_float::from_chars(s.data(), s.data() + s.size(), v, fast_float::chars_format::general);
  if (r.ec != std::errc() || r.ptr != s.data() + s.size() || !std::isfinite(v)) {
    bad = true;
    return std::nullopt;
  }
  return negative ? -v : v;
}

bool number_out_of_range(std::string_view cell) noexcept {
  std::string_view s = trim(cell);
  if (!s.empty() && (s.front() == '+' || s.front() == '-')) s.remove_prefix(1);
  if (s.empty() || !(is_digit(s.front()) || (s.front() == '.' && s.size() > 1 && is_digit(s[1]))))
    return false;
  double v = 0.0;
  const auto r =
      fast_float::from_chars(s.data(), s.data() + s.size(), v, fast_float::chars_format::general);
  return r.ptr == s.data() + s.size() && (r.ec == std::errc::result_out_of_range || std::isinf(v));
}

std::string bad_number_message(std::string_view cell) {
  if (number_out_of_range(cell))
    return "number out of range (beyond +-1.8e308, the range of double): " + quote_cell(cell);
  return "not a decimal number: " + quote_cell(cell);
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
  if (column < selected_.size()) {
    selected_[column] = 1;
    tail_ = std::max(tail_, column + 1);
  }
}

void CsvReader::select_text(std::size_t column) {
  if (column < selected_.size()) {
    selected_[column] = 2;
    tail_ = std::max(tail_, column + 1);
  }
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

std::optional<Error> open_input(const std::string& path, int& fd) {
  // "-" is standard input (a copy of its descriptor: closing it leaves stdin open).
  fd = path == "-" ? ::fcntl(STDIN_FILENO, F_DUPFD_CLOEXEC, 0)
                   : ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd >= 0) return std::nullopt;
  Error e;
  e.kind = Error::Kind::io;
  e.file = path;
  e.message = std::string("cannot open: ") + std::strerror(errno);
  return e;
}

std::string input_name(const std::string& path) {
  return path == "-" ? std::string("<stdin>") : path;
}

std::optional<Error> CsvReader::open(const std::string& path) {
  int fd = -1;
  if (auto e = open_input(path, fd)) return e;
  return open(fd, input_name(path), {});
}

std::optional<Error> CsvReader::open(int fd, std::string display_name,
                                     std::string_view already_read) {
  path_ = std::move(display_name);
  fd_ = fd;
  // A file smaller than a read chunk gets a buffer of its size (at least 4 KiB): opening
  // many small files stays cheap. The buffer grows when a line fills it.
  std::size_t chunk = kChunk;
  struct stat st {};
  if (::fstat(fd_, &st) == 0 && S_ISREG(st.st_mode) && st.st_size >= 0 &&
      static_cast<std::uint64_t>(st.st_size) < kChunk)
    chunk = std::max<std::size_t>(4096, static_cast<std::size_t>(st.st_size) + 1);
  chunk = std::max(chunk, already_read.size());
  buffer_.resize(chunk + kPadding);
  data_ = buffer_.data();
  if (!already_read.empty()) std::memcpy(buffer_.data(), already_read.data(), already_read.size());
  end_ = already_read.size();
  bytes_total_ = already_read.size();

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
    if (has_nul(line)) return error_;
    if (line_no_ == 1 && line.size() >= 3 && std::memcmp(line.data(), "\xEF\xBB\xBF", 3) == 0)
      line.remove_prefix(3);  // UTF-8 byte order mark
    if (!is_comment_or_blank(line)) break;
  }

  std::unordered_set<std::string_view> seen;
  std::size_t pos = 0;
  for (std::size_t col = 0;; ++col) {
    const std::size_t comma = line.find(',', pos);
    const std::string_view name = trim(
        line.substr(pos, comma == std::string_view::npos ? std::string_view::npos : comma - pos));
    if (name.empty()) {
      fail(col, "empty column name in the header");
      return error_;
    }
    for (const char ch : name) {
      const auto u = static_cast<unsigned char>(ch);
      if (u < 0x20 || u == 0x7f) {
        fail(col, "the header is not text: column name " + quote_cell(name));
        return error_;
      }
    }
    header_.emplace_back(name);
    if (comma == std::string_view::npos) break;
    pos = comma + 1;
  }
  for (std::size_t col = 0; col < header_.size(); ++col) {
    if (!seen.insert(header_[col]).second) {
      fail(col, "duplicate column name " + quote_cell(header_[col]) + " in the header");
      return error_;
    }
  }
  selected_.assign(header_.size(), 0);
  present_.assign(header_.size(), 0);
  values_.assign(header_.size(), 0.0);
  texts_.assign(header_.size(), std::string_view());
  return std::nullopt;
}

bool CsvReader::has_nul(std::string_view line) {
  const void* nul = std::memchr(line.data(), '\0', line.size());
  if (nul == nullptr) return false;
  const auto at = static_cast<std::size_t>(static_cast<const char*>(nul) - line.data());
  error_ = Error{};
  error_.file = path_;
  error_.line = line_no_;
  error_.column = 1 + static_cast<std::size_t>(std::count(
                          line.begin(), line.begin() + static_cast<std::ptrdiff_t>(at), ','));
  if (error_.column <= header_.size()) error_.column_name = header_[error_.column - 1];
  error_.message = "binary data (a NUL byte) where text is expected";
  return true;
}

bool CsvReader::read_error(int err) {
  error_ = Error{};
  error_.kind = Error::Kind::io;
  error_.file = path_;
  error_.line = line_no_ + 1;
  error_.message = std::string("read error: ") + std::strerror(err);
  return false;
}

bool CsvReader::refill() {
  // Move the partial line to the front, grow when one line fills the buffer, read more.
  if (begin_ > 0) {
    std::memmove(buffer_.data(), buffer_.data() + begin_, end_ - begin_);
    end_ -= begin_;
    begin_ = 0;
  }
  const std::size_t capacity = buffer_.size() - kPadding;
  if (end_ == capacity) {
    // One line fills the buffer. Before it grows: a NUL byte means binary data (no need
    // to wait for a newline that /dev/zero never sends), and a line has a bounded length.
    if (has_nul(std::string_view(buffer_.data(), end_))) {
      error_.line = line_no_ + 1;  // the line not read to its end yet
      return false;
    }
    if (capacity >= kMaxLineBytes) {
      error_ = Error{};
      error_.file = path_;
      error_.line = line_no_ + 1;
      error_.column = 1;
      error_.message =
          "line longer than " + std::to_string(kMaxLineBytes >> 20) +
          " MiB: not a sensor log (it starts " +
          quote_cell(std::string_view(buffer_.data(), std::min<std::size_t>(end_, 32))) + ")";
      return false;
    }
    buffer_.resize(std::min(2 * capacity, kMaxLineBytes) + kPadding);
  }
  data_ = buffer_.data();
  ssize_t n;
  do {
    n = ::read(fd_, buffer_.data() + end_, buffer_.size() - kPadding - end_);
  } while (n < 0 && errno == EINTR);
  if (n < 0) return read_error(errno);
  if (n == 0) eof_ = true;
  end_ += static_cast<std::size_t>(n);
  bytes_total_ += static_cast<std::uint64_t>(n);
  return true;
}

CsvReader::LineStatus CsvReader::next_line(std::string_view& line) {
  for (;;) {
    const char* const data = data_;
    const void* nl = std::memchr(data + begin_, '\n', end_ - begin_);
    if (nl != nullptr || (eof_ && begin_ < end_)) {
      const std::size_t stop =
          nl != nullptr ? static_cast<std::size_t>(static_cast<const char*>(nl) - data) : end_;
      line = std::string_view(data + begin_, stop - begin_);
      begin_ = nl != nullptr ? stop + 1 : end_;
      ++line_no_;
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      return LineStatus::line;
    }
    if (eof_) return LineStatus::end;
    if (!refill()) return LineStatus::error;
  }
}

ReadStatus CsvReader::next() {
  std::string_view line;
  for (;;) {
    switch (next_line(line)) {
      case LineStatus::error:
        return ReadStatus::error;
      case LineStatus::end:
        return ReadStatus::end;
      case LineStatus::line:
        break;
    }
    if (is_comment_or_blank(line)) {
      if (has_nul(line)) return ReadStatus::error;
      continue;
    }
    return parse_row(line) ? ReadStatus::row : ReadStatus::error;
  }
}

bool CsvReader::fail_row(std::string_view line, std::size_t column, std::string message) {
  // A NUL byte anywhere in the line is the error to report, whatever else is wrong.
  if (has_nul(line)) return false;
  return fail(column, std::move(message));
}

// One pass over the line, left to right. The cells up to the last selected column are
// delimited one by one, the selected ones parsed on the way (by parse_plain_decimal()
// or, for anything else, parse_number()); the cells after it are only counted. A cell
// that parsed as a number holds no NUL byte, so only the others are checked for one.
// The errors are those of a plain left-to-right check of the line, NUL bytes first.
bool CsvReader::parse_row(std::string_view line) {
  const std::size_t n = header_.size();
  const char* p = line.data();
  const char* const end = p + line.size();
  const auto truncated = [&](std::size_t cells) {
    return fail_row(
        line, cells,
        "truncated row: " + std::to_string(cells) + " cells, the header has " + std::to_string(n));
  };
  const auto too_many = [&](std::size_t cells) {
    return fail_row(
        line, n,
        "too many cells: " + std::to_string(cells) + ", the header has " + std::to_string(n));
  };
  bool nul = false;
  for (std::size_t col = 0; col < tail_; ++col) {
    const char* stop = nullptr;
    if (selected_[col] != 1) {
      for (stop = p; stop != end && *stop != ','; ++stop) nul |= *stop == '\0';
      if (selected_[col] == 2) {
        texts_[col] = trim(std::string_view(p, static_cast<std::size_t>(stop - p)));
        present_[col] = texts_[col].empty() ? 0 : 1;
      }
    } else if (double v = 0.0; (stop = parse_plain_decimal(p, end, v)) != nullptr) {
      present_[col] = stop != p ? 1 : 0;
      values_[col] = v;
      texts_[col] = std::string_view(p, static_cast<std::size_t>(stop - p));
    } else {
      const auto* comma =
          static_cast<const char*>(std::memchr(p, ',', static_cast<std::size_t>(end - p)));
      stop = comma != nullptr ? comma : end;
      if (comma == nullptr && col + 1 < n) return truncated(col + 1);
      bool bad = false;
      const std::string_view cell(p, static_cast<std::size_t>(stop - p));
      const std::optional<double> value = parse_number(cell, bad);
      if (bad) return fail_row(line, col, bad_number_message(cell));
      present_[col] = value.has_value() ? 1 : 0;
      values_[col] = value.value_or(0.0);
      texts_[col] = trim(cell);
    }
    if (stop == end) {
      if (col + 1 < n) return truncated(col + 1);
      return !(nul && has_nul(line));  // the last cell: a complete row
    }
    p = stop + 1;
    if (col + 1 == n) return too_many(n + 1 + static_cast<std::size_t>(std::count(p, end, ',')));
  }
  // Columns tail_ to n - 1, none selected, start at p: n - tail_ - 1 commas to come.
  const CellCount rest = count_cells(p, end);
  if ((nul || rest.nul) && has_nul(line)) return false;
  const std::size_t cells = tail_ + rest.commas + 1;
  if (cells < n) return truncated(cells);
  if (cells > n) return too_many(cells);
  return true;
}

}  // namespace spinroll::io
