#include "spinroll/io/estimate_file.hpp"

#include <charconv>
#include <cstring>

#include "spinroll/io/binary_estimate.hpp"
#include "spinroll/io/number_format.hpp"

namespace spinroll::io {
namespace {

char* format_update(char* p, const UpdateDiagnostics<double>& d) noexcept {
  *p++ = ',';
  if (d.status == UpdateStatus::skipped) {
    *p++ = ',';
    return p;
  }
  p = format_fixed(p, d.innovation, 9);
  *p++ = ',';
  return format_fixed(p, d.test_ratio, 6);
}

}  // namespace

void append_estimate_header(std::string& out, bool diagnostics, bool t_sample) {
  out +=
      "t,roll,roll_unwrapped,rate,gyro_bias,gyro_scale_error,roll_sigma,sources,gyro_bias_sigma,"
      "gyro_scale_error_sigma,health";
  if (diagnostics) out += ",mag_innovation,mag_test_ratio,optical_innovation,optical_test_ratio";
  if (t_sample) out += ",t_sample";
  out += '\n';
}

void append_estimate_row(std::string& out, const EstimateRow& r, bool diagnostics, bool t_sample) {
  // Formatted into a local buffer (12 numbers at most) and appended in one piece.
  char buf[16 * kMaxNumberChars];
  char* p = buf;
  if (r.t_text_size == 0) {
    p = format_shortest(p, r.t_s);
  } else {
    std::memcpy(p, r.t_text.data(), r.t_text_size);
    p += r.t_text_size;
  }
  *p++ = ',';
  p = format_fixed(p, r.roll_rad, 9);
  *p++ = ',';
  p = format_fixed(p, r.roll_unwrapped_rad, 9);
  *p++ = ',';
  p = format_fixed(p, r.rate_rad_s, 6);
  *p++ = ',';
  p = format_fixed(p, r.gyro_bias_rad_s, 9);
  *p++ = ',';
  p = format_fixed(p, r.gyro_scale_error, 9);
  *p++ = ',';
  p = format_fixed(p, r.roll_sigma_rad, 12);
  *p++ = ',';
  p = std::to_chars(p, p + 4, unsigned{r.sources}).ptr;
  *p++ = ',';
  p = format_fixed(p, r.gyro_bias_sigma_rad_s, 12);
  *p++ = ',';
  p = format_fixed(p, r.gyro_scale_error_sigma, 12);
  *p++ = ',';
  const std::string_view health = to_string(r.health);
  std::memcpy(p, health.data(), health.size());
  p += health.size();
  if (diagnostics) {
    p = format_update(p, r.mag);
    p = format_update(p, r.optical);
  }
  if (t_sample) {
    *p++ = ',';
    p = format_shortest(p, r.t_s);
  }
  *p++ = '\n';
  out.append(buf, p);
}

void EstimateFormat::header(std::string& out) {
  if (encoding_ == EstimateEncoding::binary)
    append_binary_estimate_header(out, diagnostics_, t_sample_);
  else
    append_estimate_header(out, diagnostics_, t_sample_);
  header_ = true;
}

void EstimateFormat::append_row(std::string& out, const EstimateRow& row) {
  if (!header_) {
    t_sample_ = row.retimed;
    header(out);
  }
  if (encoding_ == EstimateEncoding::binary)
    append_binary_estimate_row(out, row, diagnostics_, t_sample_);
  else
    append_estimate_row(out, row, diagnostics_, t_sample_);
}

void EstimateFormat::append_header(std::string& out, bool t_sample) {
  if (header_) return;
  t_sample_ = t_sample;
  header(out);
}

void EstimateFormat::append_end(std::string& out) {
  if (header_) return;
  t_sample_ = false;
  header(out);
}

}  // namespace spinroll::io
