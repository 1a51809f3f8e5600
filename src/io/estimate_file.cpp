#include "spinroll/io/estimate_file.hpp"

#include "spinroll/io/number_format.hpp"

namespace spinroll::io {

void append_estimate_header(std::string& out) {
  out +=
      "t,roll,roll_unwrapped,rate,gyro_bias,gyro_scale_error,roll_sigma,"
      "mag_used,mag_innovation,mag_test_ratio\n";
}

void append_estimate_row(std::string& out, const EstimateRow& r) {
  append_shortest(out, r.t_s);
  out += ',';
  append_fixed(out, r.roll_rad, 9);
  out += ',';
  append_fixed(out, r.roll_unwrapped_rad, 9);
  out += ',';
  append_fixed(out, r.rate_rad_s, 9);
  out += ',';
  append_fixed(out, r.gyro_bias_rad_s, 10);
  out += ',';
  append_fixed(out, r.gyro_scale_error, 10);
  out += ',';
  append_fixed(out, r.roll_sigma_rad, 12);
  out += ',';
  if (r.mag_sample) {
    out += r.mag.accepted() ? '1' : '0';
    out += ',';
    if (r.mag.status != UpdateStatus::skipped) {
      append_fixed(out, r.mag.innovation, 9);
      out += ',';
      append_fixed(out, r.mag.test_ratio, 6);
    } else {
      out += ',';
    }
  } else {
    out += ",,";
  }
  out += '\n';
}

}  // namespace spinroll::io
