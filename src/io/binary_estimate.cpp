#include "spinroll/io/binary_estimate.hpp"

#include <fast_float/fast_float.h>
#include <unistd.h>

#include <bit>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>

namespace spinroll::io {
namespace {

static_assert(std::endian::native == std::endian::little,
              "the binary estimate is written in the machine's byte order: little-endian");

constexpr std::size_t kHeaderFixed = 8 + 3 * 4;  // magic, header size, columns, record size
constexpr std::size_t kMaxColumns = 64;
constexpr std::size_t kReadChunk = std::size_t{1} << 20;

void put_u32(std::string& out, std::uint32_t v) {
  char b[4];
  std::memcpy(b, &v, 4);
  out.append(b, 4);
}

std::uint32_t get_u32(const char* p) noexcept {
  std::uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

char* put_f64(char* p, double v) noexcept {
  std::memcpy(p, &v, 8);
  return p + 8;
}

// The row's `t`: the log's stamp as written (its text) when there is one.
double log_time(const EstimateRow& r) noexcept {
  double t = r.t_s;
  if (r.t_text_size > 0) {
    const char* b = r.t_text.data();
    (void)fast_float::from_chars(b, b + r.t_text_size, t);
  }
  return t;
}

char* put_update(char* p, const UpdateDiagnostics<double>& d) noexcept {
  const bool none = d.status == UpdateStatus::skipped;
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  p = put_f64(p, none ? nan : d.innovation);
  return put_f64(p, none ? nan : d.test_ratio);
}

}  // namespace

std::vector<BinaryColumn> binary_estimate_columns(bool diagnostics, bool t_sample) {
  std::vector<BinaryColumn> c = {{"t", BinaryType::f64},
                                 {"roll", BinaryType::f64},
                                 {"roll_unwrapped", BinaryType::f64},
                                 {"rate", BinaryType::f64},
                                 {"gyro_bias", BinaryType::f64},
                                 {"gyro_scale_error", BinaryType::f64},
                                 {"roll_sigma", BinaryType::f64},
                                 {"sources", BinaryType::u8},
                                 {"gyro_bias_sigma", BinaryType::f64},
                                 {"gyro_scale_error_sigma", BinaryType::f64},
                                 {"health", BinaryType::u8}};
  if (diagnostics)
    for (const char* n :
         {"mag_innovation", "mag_test_ratio", "optical_innovation", "optical_test_ratio"})
      c.push_back({n, BinaryType::f64});
  if (t_sample) c.push_back({"t_sample", BinaryType::f64});
  return c;
}

void append_binary_estimate_header(std::string& out, bool diagnostics, bool t_sample) {
  const auto columns = binary_estimate_columns(diagnostics, t_sample);
  std::size_t record = 0, names = 0;
  for (const auto& c : columns) {
    record += size_of(c.type);
    names += 2 + c.name.size();
  }
  const std::size_t header = (kHeaderFixed + names + 7) / 8 * 8;
  const std::size_t start = out.size();
  out.append(kBinaryEstimateMagic);
  put_u32(out, static_cast<std::uint32_t>(header));
  put_u32(out, static_cast<std::uint32_t>(columns.size()));
  put_u32(out, static_cast<std::uint32_t>(record));
  for (const auto& c : columns) {
    out += static_cast<char>(c.type);
    out += static_cast<char>(c.name.size());
    out += c.name;
  }
  out.append(start + header - out.size(), '\0');
}

void append_binary_estimate_row(std::string& out, const EstimateRow& r, bool diagnostics,
                                bool t_sample) {
  char buf[16 * 8];
  char* p = buf;
  p = put_f64(p, log_time(r));
  p = put_f64(p, r.roll_rad);
  p = put_f64(p, r.roll_unwrapped_rad);
  p = put_f64(p, r.rate_rad_s);
  p = put_f64(p, r.gyro_bias_rad_s);
  p = put_f64(p, r.gyro_scale_error);
  p = put_f64(p, r.roll_sigma_rad);
  *p++ = static_cast<char>(r.sources);
  p = put_f64(p, r.gyro_bias_sigma_rad_s);
  p = put_f64(p, r.gyro_scale_error_sigma);
  *p++ = static_cast<char>(r.health);
  if (diagnostics) {
    p = put_update(p, r.mag);
    p = put_update(p, r.optical);
  }
  if (t_sample) p = put_f64(p, r.t_s);
  out.append(buf, p);
}

BinaryEstimateReader::~BinaryEstimateReader() {
  if (fd_ >= 0) ::close(fd_);
}

std::optional<std::size_t> BinaryEstimateReader::find(std::string_view name) const noexcept {
  for (std::size_t i = 0; i < columns_.size(); ++i)
    if (columns_[i].name == name) return i;
  return std::nullopt;
}

bool BinaryEstimateReader::fill(std::size_t bytes, std::optional<Error>& error) {
  while (end_ - begin_ < bytes && !eof_) {
    if (begin_ > 0) {
      std::memmove(buffer_.data(), buffer_.data() + begin_, end_ - begin_);
      end_ -= begin_;
      begin_ = 0;
    }
    if (buffer_.size() < bytes) buffer_.resize(bytes);
    ssize_t n;
    do {
      n = ::read(fd_, buffer_.data() + end_, buffer_.size() - end_);
    } while (n < 0 && errno == EINTR);
    if (n < 0) {
      Error e;
      e.kind = Error::Kind::io;
      e.file = name_;
      e.message = std::string("read error: ") + std::strerror(errno);
      error = e;
      return false;
    }
    if (n == 0) eof_ = true;
    end_ += static_cast<std::size_t>(n);
  }
  return end_ - begin_ >= bytes;
}

std::optional<Error> BinaryEstimateReader::open(int fd, std::string name,
                                                std::string_view already_read) {
  fd_ = fd;
  name_ = std::move(name);
  buffer_.assign(kReadChunk, '\0');
  if (!already_read.empty()) std::memcpy(buffer_.data(), already_read.data(), already_read.size());
  end_ = already_read.size();
  const auto bad = [&](std::string message) {
    Error e;
    e.file = name_;
    e.message = "binary estimate header: " + std::move(message);
    return e;
  };
  std::optional<Error> error;
  if (!fill(kHeaderFixed, error)) return error ? error : bad("the file ends within it");
  const char* h = buffer_.data() + begin_;
  if (std::string_view(h, 8) != kBinaryEstimateMagic) return bad("not a binary estimate");
  header_size_ = get_u32(h + 8);
  const std::size_t count = get_u32(h + 12);
  record_size_ = get_u32(h + 16);
  if (count == 0 || count > kMaxColumns) return bad(std::to_string(count) + " columns");
  if (header_size_ < kHeaderFixed || header_size_ > kHeaderFixed + count * 257)
    return bad("header size " + std::to_string(header_size_));
  if (!fill(header_size_, error)) return error ? error : bad("the file ends within it");
  h = buffer_.data() + begin_;
  std::size_t pos = kHeaderFixed, offset = 0;
  for (std::size_t i = 0; i < count; ++i) {
    if (pos + 2 > header_size_) return bad("column " + std::to_string(i + 1) + " past its end");
    const auto type = static_cast<BinaryType>(static_cast<unsigned char>(h[pos]));
    const std::size_t len = static_cast<unsigned char>(h[pos + 1]);
    if (type != BinaryType::f64 && type != BinaryType::u8)
      return bad("column " + std::to_string(i + 1) + ": unknown type code " +
                 std::to_string(static_cast<unsigned>(type)));
    if (len == 0 || pos + 2 + len > header_size_)
      return bad("column " + std::to_string(i + 1) + ": bad name length");
    columns_.push_back({std::string(h + pos + 2, len), type});
    offset_.push_back(offset);
    offset += size_of(type);
    pos += 2 + len;
  }
  if (offset != record_size_)
    return bad("record size " + std::to_string(record_size_) + ", the columns make " +
               std::to_string(offset));
  begin_ += header_size_;
  return std::nullopt;
}

bool BinaryEstimateReader::next(std::optional<Error>& error) {
  if (current_ != nullptr) begin_ += record_size_;
  current_ = nullptr;
  if (!fill(record_size_, error)) {
    if (error) return false;
    if (end_ != begin_) {
      Error e;
      e.file = name_;
      e.message = "the file ends within record " + std::to_string(record_ + 1) + " (" +
                  std::to_string(end_ - begin_) + " of its " + std::to_string(record_size_) +
                  " bytes)";
      error = e;
    }
    return false;
  }
  current_ = buffer_.data() + begin_;
  ++record_;
  return true;
}

double BinaryEstimateReader::value(std::size_t column) const noexcept {
  const char* p = current_ + offset_[column];
  if (columns_[column].type == BinaryType::u8) return static_cast<unsigned char>(*p);
  double v;
  std::memcpy(&v, p, 8);
  return v;
}

Error BinaryEstimateReader::error_at(std::size_t column, std::string message) const {
  Error e;
  e.file = name_;
  if (column < columns_.size()) e.column_name = columns_[column].name;
  e.message = "record " + std::to_string(record_) + ": " + std::move(message);
  return e;
}

}  // namespace spinroll::io
